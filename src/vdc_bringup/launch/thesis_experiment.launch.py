"""Launch the node graph on a normal ROS 2 Jazzy install.

    ros2 launch vdc_bringup thesis_experiment.launch.py law:=vdc_bsi duration:=120
    ros2 launch vdc_bringup thesis_experiment.launch.py target:=emulator   # bridge + emulator
    ros2 launch vdc_bringup thesis_experiment.launch.py target:=hardware mode:=realtime

Arguments: law (pid | vdc | vdc_bsi | vdc_adaptive), mode (lockstep | realtime), duration
[s], bag (output directory; empty = bags/<date-time>), record (true | false), target
(sim: the simulator node; emulator: the hardware bridge and the target emulator; hardware:
the bridge alone, in front of the rig's I/O board), namespace.
The project's own launcher (vdc_bringup.graph, used by ``make demo``) starts the same
processes with the same parameters where ``ros2 launch`` is not available.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    ExecuteProcess,
    GroupAction,
    SetEnvironmentVariable,
)
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node, PushRosNamespace
from launch_ros.substitutions import FindPackagePrefix


def generate_launch_description() -> LaunchDescription:
    """Plant or bridge (+ emulator), trajectory, controller and recorder."""
    config = os.path.join(get_package_share_directory('vdc_bringup'), 'config')
    law = LaunchConfiguration('law')
    mode = LaunchConfiguration('mode')
    duration = LaunchConfiguration('duration')
    lockstep = PythonExpression(["'", mode, "' == 'lockstep'"])
    sim_time = {'use_sim_time': lockstep}
    target = LaunchConfiguration('target')

    def target_is(*names: str) -> IfCondition:
        return IfCondition(PythonExpression(["'", target, f"' in {names!r}"]))

    required = ['encoder=2', 'pressures=2', 'valve_command=2', 'reference=2',
                'controller_status=1', '/clock=5']
    args = [
        DeclareLaunchArgument('law', default_value='vdc_bsi',
                              description='pid | vdc | vdc_bsi | vdc_adaptive'),
        DeclareLaunchArgument('mode', default_value='lockstep',
                              description='lockstep | realtime'),
        DeclareLaunchArgument('duration', default_value='120.0',
                              description='simulated seconds [s]'),
        DeclareLaunchArgument('bag', default_value='', description='bag directory'),
        DeclareLaunchArgument('record', default_value='true'),
        DeclareLaunchArgument('target', default_value='sim',
                              description='sim | emulator (bridge + emulator) | hardware'),
        DeclareLaunchArgument('namespace', default_value=''),
    ]
    nodes = GroupAction([
        PushRosNamespace(LaunchConfiguration('namespace')),
        Node(package='vdc_bags', executable='recorder', name='recorder',
             parameters=[{'output': LaunchConfiguration('bag')}, sim_time],
             condition=IfCondition(LaunchConfiguration('record'))),
        Node(package='vdc_controller', executable='vdc_controller', name='vdc_controller',
             parameters=[os.path.join(config, 'controller.yaml'),
                         {'law': law, 'mode': mode}, sim_time]),
        Node(package='trajectory_gen', executable='trajectory_gen', name='trajectory_gen',
             parameters=[os.path.join(config, 'trajectory.yaml'),
                         {'mode': mode, 'duration': duration}, sim_time]),
        Node(package='hydraulic_plant_sim', executable='plant_sim',
             name='hydraulic_plant_sim',
             parameters=[os.path.join(config, 'plant.yaml'),
                         {'sim.mode': mode, 'sim.duration': duration,
                          'sim.required_subscribers': required}],
             condition=target_is('sim')),
        Node(package='vdc_hardware_bridge', executable='hardware_bridge',
             name='hardware_bridge',
             parameters=[os.path.join(config, 'bridge.yaml'),
                         {'mode': mode, 'required_subscribers': required}],
             condition=target_is('emulator', 'hardware')),
        ExecuteProcess(
            cmd=[PathJoinSubstitution([FindPackagePrefix('vdc_hardware_bridge'), 'lib',
                                       'vdc_hardware_bridge', 'rig_emulator']),
                 '--mode', mode, '--duration', duration,
                 '--plant-config', os.path.join(config, 'plant.yaml')],
             output='screen', condition=target_is('emulator')),
    ])
    # UDP only: a killed subscriber must not stall a publisher (README, fail-safes).
    transports = SetEnvironmentVariable('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    return LaunchDescription([*args, transports, nodes])
