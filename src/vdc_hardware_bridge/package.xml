<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vdc_hardware_bridge</name>
  <version>0.1.0</version>
  <description>Hardware bridge to a real-time I/O target over UDP (lifecycle node), and a target emulator running the plant model behind the same protocol.</description>
  <maintainer email="maintainers@hydraulic-vdc.org">Hydraulic VDC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>hydraulic_plant_sim</exec_depend>
  <exec_depend>vdc_interfaces</exec_depend>
  <exec_depend>vdc_ros_common</exec_depend>

  <exec_depend>vdc_common</exec_depend>
  <exec_depend>vdc_experiments</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
