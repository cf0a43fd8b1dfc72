<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vdc_common</name>
  <version>0.1.0</version>
  <description>Pure building blocks shared by every package (no ROS): SI units, the run Mode, the valve guard (dead-man, voltage limit, latched faults) and the lock-step start gate.</description>
  <maintainer email="maintainers@hydraulic-vdc.org">Hydraulic VDC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
