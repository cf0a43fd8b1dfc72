<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout for a vdc experiment bag: File > Load layout, then load the .mcap.
     The law's own terms are ControllerStatus.term_values, named by term_names (the same
     order in every message of a run); for every VDC law term_values[8..10] = theta_b_1..3. -->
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
      <DockArea name="theta_b_1..3 (term_values[8..10] of a VDC law)">
        <plot style="Lines" mode="TimeSeries">
          <range left="0" right="120" top="1" bottom="-1"/>
          <limitY/>
          <curve name="/controller_status/term_values[8]" color="#1f77b4"/>
          <curve name="/controller_status/term_values[9]" color="#d62728"/>
          <curve name="/controller_status/term_values[10]" color="#2ca02c"/>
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
