# Settings every node of the graph shares. ROS applies "/**" to every node that loads this
# file. On the command line pass it after the node's own file, so that -p overrides win:
#   --params-file config/<node>.yaml --params-file config/common.yaml -p name:=value
# (rcl orders its entries by first appearance and -p joins "/**": vdc_bringup.graph).
# The launch file passes it first (its values go under each node's own name, after it).
# Each value is declared once, here; the nodes read it through
# vdc_ros_common.params.declare_common.
/**:
  ros__parameters:
    mode: lockstep                  # [-] design: lockstep (simulated time, /clock) | realtime (wall clock)
    control_period: 0.001           # [s] thesis 4.1: 1 ms sample time (dSPACE)
