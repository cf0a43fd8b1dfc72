<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vdc_experiments</name>
  <version>0.1.0</version>
  <description>Experiments on the core, no ROS: the closed loop, the offline thesis experiment, Ziegler-Nichols, tracking metrics (mu), analysis of recorded runs, plots and the shared results report.</description>
  <maintainer email="maintainers@hydraulic-vdc.org">Hydraulic VDC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>hydraulic_plant_sim</exec_depend>
  <exec_depend>vdc_controller</exec_depend>
  <exec_depend>trajectory_gen</exec_depend>
  <exec_depend>vdc_common</exec_depend>
  <exec_depend>vdc_bags</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
