<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vdc_controller</name>
  <version>0.1.0</version>
  <description>Virtual decomposition control with an adaptive backlash inverse (Tao and Kokotovic), and the Ziegler-Nichols PID baseline.</description>
  <maintainer email="maintainers@hydraulic-vdc.org">Hydraulic VDC maintainers</maintainer>
  <license>Apache-2.0</license>

    <exec_depend>python3-numpy</exec_depend>

    <exec_depend>rclpy</exec_depend>
    <exec_depend>vdc_interfaces</exec_depend>
    <exec_depend>vdc_ros_common</exec_depend>

  <exec_depend>vdc_common</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
