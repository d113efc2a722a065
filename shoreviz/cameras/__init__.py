"""Camera models and pose models: where a pixel is computed.

- :mod:`.base`: the :class:`CameraModel` and :class:`PoseModel` Protocols and the one
  "pixel is on the image" test, :func:`in_image`.
- :mod:`.frame`: :class:`FrameCamera`, the drone's pinhole + Brown camera, and reading DJI
  and JSON calibrations.
- :mod:`.pose`: :class:`AttitudePose` (yaw, pitch, roll) and :func:`pixels`, the single
  entry point from pose parameters to pixels.
"""

from .base import CameraModel, PoseModel, in_image
from .frame import FC6310R, FC6310R_DEWARP, FrameCamera, parse_dewarp_data
from .pose import ATTITUDE, AttitudePose, normal_jacobian, pixels, pixels_at

__all__ = [
    "ATTITUDE", "FC6310R", "FC6310R_DEWARP", "AttitudePose", "CameraModel", "FrameCamera", "PoseModel",
    "in_image", "normal_jacobian", "parse_dewarp_data", "pixels", "pixels_at",
]
