"""Topic names and QoS of the node graph (relative names, so namespaces and remaps work)."""

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from vdc_common.modes import Mode

ENCODER = 'encoder'
PRESSURES = 'pressures'
VALVE_COMMAND = 'valve_command'
REFERENCE = 'reference'
CONTROLLER_STATUS = 'controller_status'

# Reliable with a deep queue: in lock-step nothing may be lost, and the queue absorbs the
# few periods a slow subscriber (the recorder) may lag.
DATA_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE)

# Real time: a controller must act on the newest sample, never work through a backlog.
LATEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE)


def subscription_qos(mode: Mode) -> QoSProfile:
    """DATA_QOS in lock-step (nothing may be dropped), LATEST_QOS in real time."""
    return DATA_QOS if mode == Mode.LOCKSTEP else LATEST_QOS
