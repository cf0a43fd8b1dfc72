<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vdc_testing</name>
  <version>0.1.0</version>
  <description>Test support: the fault-injection harness (make faults) and the probe node it drives the real nodes with.</description>
  <maintainer email="maintainers@hydraulic-vdc.org">Hydraulic VDC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>vdc_interfaces</exec_depend>
  <exec_depend>vdc_ros_common</exec_depend>
  <exec_depend>vdc_bags</exec_depend>
  <exec_depend>vdc_bringup</exec_depend>
  <exec_depend>vdc_experiments</exec_depend>

  <exec_depend>vdc_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
