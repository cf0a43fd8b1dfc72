# Settings every node of the graph shares. ROS applies "/**" to every node that loads this
# file (pass it first: --params-file config/common.yaml --params-file config/<node>.yaml).
# Each value is declared once, here; the nodes read it through
# vdc_ros_common.params.declare_common.
/**:
  ros__parameters:
    mode: lockstep                  # lockstep (simulated time, /clock) | realtime (wall clock); issue 3
    control_period: 0.001           # [s] thesis 4.1: 1 ms sample time (dSPACE)
