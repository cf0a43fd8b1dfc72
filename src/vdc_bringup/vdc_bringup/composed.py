"""The lock-step loop composed: simulator, trajectory and controller in one process.

ROS 2 composition for rclpy: the same three node classes that ``ros2 run``
starts one per process (``hydraulic_plant_sim``, ``trajectory_gen``, ``vdc_controller``)
are built in one process and spun by one executor. With the lean executor's
intra-process delivery (``realtime.intra_process``, on by default) a message from one of
them to another is a direct call while nothing outside the process subscribes to its topic:
no serialization, no DDS history, no wakeup; a topic that something else subscribes to (the
recorder, ``ros2 topic echo``, a node of another process) goes through DDS as before, so
each sees the same graph as with separate processes, and the bags are byte-identical
(``test_graph.py``; ``vdc_ros_common.intra_process``).

Lock-step only: the controller and the trajectory follow the plant's /clock
(``use_sim_time`` true, set here on those two only), the plant keeps the steady clock. A
real-time rig keeps separate processes, each with its own priority (docs/realtime.md).

Parameters are each node's own, as for separate processes: give the three node files, then
``common.yaml``; a ``-p`` override reaches every node that declares the parameter
(``law`` the controller, ``sim.duration`` the plant, ``duration`` the trajectory). The
plant's ``realtime.*`` settings apply to the process.

Run::

    ros2 run vdc_bringup lockstep_composed --ros-args --params-file config/plant.yaml
      --params-file config/trajectory.yaml --params-file config/controller.yaml
      --params-file config/common.yaml -p law:=vdc_bsi -p sim.duration:=120.0
      -p duration:=120.0

(one line).
"""

from __future__ import annotations

from rclpy.node import Node
from rclpy.parameter import Parameter

from hydraulic_plant_sim.plant_node import PlantSimNode
from trajectory_gen.trajectory_node import TrajectoryNode
from vdc_common.modes import Mode
from vdc_controller.controller_node import ControllerNode
from vdc_ros_common.node_main import run_nodes
from vdc_ros_common.params import ParameterError

#: Built in this order; the first one's ``realtime.*`` settings apply to the process.
NODES = (PlantSimNode, ControllerNode, TrajectoryNode)


def follow_sim_time(nodes: list[Node]) -> None:
    """Put the controller and the trajectory on the plant's /clock.

    Raises:
        ParameterError: unless every node is in lock-step mode.
    """
    for node in nodes:
        if getattr(node, 'mode', None) is not Mode.LOCKSTEP:
            raise ParameterError(f'{node.get_name()}: mode must be lockstep in the composed '
                                 'loop (a real-time rig runs separate processes)')
    for node in nodes:
        if not isinstance(node, PlantSimNode):
            node.set_parameters([Parameter('use_sim_time', value=True)])


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vdc_bringup lockstep_composed``."""
    return run_nodes(NODES, args, prepare=follow_sim_time)


if __name__ == '__main__':
    raise SystemExit(main())
