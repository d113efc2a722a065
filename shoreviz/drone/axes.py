"""The axes the drone's search runs in (``correct --search-axes``).

For a camera near the nadir the paper's yaw, pitch and roll are three distinct turns. For an
oblique one they are not: yaw turns the camera about the vertical and roll about image-up, which
points almost straight up when the camera looks near the horizon, so the two are nearly one
rotation (a Narrabeen frame, 76.6 deg from the nadir: 1 deg of roll is 1.03 deg of azimuth and
0.24 deg of swing). A search level of sigma deg in the paper's angles then reaches only about
sigma / 4 of swing about the optical axis, and a whole search about 1.4 deg from
``--sigma-max 3``. Turns about the start camera's own axes
(:class:`~shoreviz.cameras.pose.CameraAxesPose`) reach sigma in each at every level.
"""

from __future__ import annotations

import numpy as np

from ..cameras.pose import ATTITUDE, AttitudePose, CameraAxesPose
from ..geo.frames import camera_from_enu
from .params import CorrectParams


def search_pose(initial_deg, params: CorrectParams) -> AttitudePose | CameraAxesPose:
    """The paper's yaw, pitch, roll, or turns about the start camera's own axes: with
    ``search_axes`` "camera", or "auto" and the optical axis more than ``camera_axes_from_tilt_deg``
    from the nadir; never with the paper's method (its Algorithm 1 searches its own angles)."""
    if params.search.method == "paper" or params.search_axes == "paper":
        return ATTITUDE
    if params.search_axes == "camera" or tilt_from_nadir_deg(initial_deg) > params.camera_axes_from_tilt_deg:
        return CameraAxesPose((float(initial_deg[0]), float(initial_deg[1]), float(initial_deg[2])))
    return ATTITUDE


def tilt_from_nadir_deg(angles_deg) -> float:
    """The angle of the optical axis from the nadir (deg) at paper angles."""
    return float(np.degrees(np.arccos(np.clip(-camera_from_enu(*angles_deg)[2, 2], -1.0, 1.0))))
