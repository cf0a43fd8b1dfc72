<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout for a vdc experiment bag: File > Load layout, then load the .mcap. -->
<root>
  <tabbed_widget name="Main Window" parent="main_window">
    <Tab tab_name="experiment" containers="1">
      <Container>
        <DockSplitter orientation="-" sizes="0.25;0.25;0.25;0.25" count="4">
      <DockArea name="angle and error [rad]">
        <plot style="Lines" mode="TimeSeries">
          <range left="0" right="120" top="1" bottom="-1"/>
          <limitY/>
          <curve name="/controller_status/reference_angle" color="#1f77b4"/>
          <curve name="/controller_status/measured_angle" color="#d62728"/>
          <curve name="/controller_status/error" color="#2ca02c"/>
        </plot>
      </DockArea>
      <DockArea name="valve voltage [V]">
        <plot style="Lines" mode="TimeSeries">
          <range left="0" right="120" top="1" bottom="-1"/>
          <limitY/>
          <curve name="/controller_status/command_before_inverse" color="#1f77b4"/>
          <curve name="/controller_status/command" color="#d62728"/>
        </plot>
      </DockArea>
      <DockArea name="pressures [Pa]">
        <plot style="Lines" mode="TimeSeries">
          <range left="0" right="120" top="1" bottom="-1"/>
          <limitY/>
          <curve name="/pressures/supply" color="#1f77b4"/>
          <curve name="/pressures/chamber_a" color="#d62728"/>
          <curve name="/pressures/chamber_b" color="#2ca02c"/>
        </plot>
      </DockArea>
      <DockArea name="theta_b">
        <plot style="Lines" mode="TimeSeries">
          <range left="0" right="120" top="1" bottom="-1"/>
          <limitY/>
          <curve name="/controller_status/theta_b[0]" color="#1f77b4"/>
          <curve name="/controller_status/theta_b[1]" color="#d62728"/>
          <curve name="/controller_status/theta_b[2]" color="#2ca02c"/>
        </plot>
      </DockArea>
        </DockSplitter>
      </Container>
    </Tab>
    <currentTabIndex index="0"/>
  </tabbed_widget>
  <use_relative_time_offset enabled="1"/>
  <Plugins>
    <plugin ID="DataLoad MCAP"/>
    <plugin ID="DataLoad ROS2 bags"/>
  </Plugins>
</root>
