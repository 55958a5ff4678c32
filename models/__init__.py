"""Robot descriptions: parameters, presets and (with MuJoCo) the MJCF generator.

Importing this package does not import MuJoCo; the generator lives in
``models.mjcf`` and is imported on demand.
"""

from .params import RobotParams
from .presets import PRESET_DIR, available_robots, load_robot

__all__ = ["RobotParams", "PRESET_DIR", "available_robots", "load_robot"]
