"""VDC with adaptive backlash inverse, and the PID baseline (no ROS imports)."""

from vdc_controller.errors import ControllerError
from vdc_controller.types import Reference, SensorSample

__all__ = ['ControllerError', 'Reference', 'SensorSample']
