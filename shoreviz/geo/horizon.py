"""The sea horizon a camera sees: its dip below the local level, with refraction.

From a height ``h`` above the water the line of sight that grazes the sea meets it at
``d = sqrt(2 R' h)`` and dips ``sqrt(2 h / R')`` below the level (small-angle forms of the
tangent to a sphere), with ``R' = R / (1 - k)`` the effective radius of a ray bent by
refraction coefficient ``k`` (0.13 is the standard atmosphere's; 0 is the geometric
horizon). :func:`horizon_points_enu` gives points of that line around the camera, in its
local ENU frame, for the camera model to project like any chart point.

numpy is imported by :func:`horizon_points_enu`, on its first call: the matcher's parameters
(:mod:`shoreviz.matcher.params`) take :data:`DEFAULT_REFRACTION` from here, and the command
line reads those without loading numpy.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

__all__ = ["DEFAULT_REFRACTION", "EARTH_RADIUS_M", "horizon_dip_deg", "horizon_points_enu"]

EARTH_RADIUS_M = 6_371_000.0
DEFAULT_REFRACTION = 0.13


def _effective_radius_m(refraction_k: float) -> float:
    if not 0.0 <= refraction_k < 1.0:
        raise ValueError(f"the refraction coefficient must lie in [0, 1), not {refraction_k}")
    return EARTH_RADIUS_M / (1.0 - refraction_k)


def horizon_dip_deg(height_above_water_m: float, refraction_k: float = DEFAULT_REFRACTION) -> float:
    """The horizon's dip below the local level (deg) seen from ``height_above_water_m``."""
    if height_above_water_m <= 0:
        raise ValueError("the camera must be above the water to see a horizon")
    return math.degrees(math.sqrt(2.0 * height_above_water_m / _effective_radius_m(refraction_k)))


def horizon_points_enu(height_above_water_m: float, refraction_k: float = DEFAULT_REFRACTION,
                       step_deg: float = 0.05) -> np.ndarray:
    """(N, 3) points of the sea horizon all round the camera, in its local ENU frame (metres,
    the camera at the origin): at the grazing distance, at the dip below the level."""
    import numpy as np

    r = _effective_radius_m(refraction_k)
    d = math.sqrt(2.0 * r * height_above_water_m)
    dip = math.sqrt(2.0 * height_above_water_m / r)
    az = np.radians(np.arange(0.0, 360.0, step_deg))
    return np.column_stack([d * np.sin(az), d * np.cos(az), np.full(az.size, -d * math.tan(dip))])
