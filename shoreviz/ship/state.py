"""The ship's pose: heading (and position offsets) -> the head-up observer frame.

Observer frame (docs/background/design-notes.md section 7, the seed's eq. 11 with the heading counted clockwise
from true north like a gyro compass): rows of ``camera_from_local`` are, in local ENU,

* e1' (starboard) = ( cos A, -sin A, 0)
* e2' (bow)       = ( sin A,  cos A, 0)
* e3' (up)        = ( 0,      0,     1)

for a level platform. An IMU's pitch and roll tilt it: pitch theta > 0 raises the bow
(a rotation about the starboard axis), then roll phi > 0 puts the starboard side down
(a rotation about the tilted bow axis)::

    bow       = cos(theta) b0 + sin(theta) u0
    up_1      = -sin(theta) b0 + cos(theta) u0
    starboard = cos(phi) s0 - sin(phi) up_1
    up        = sin(phi) s0 + cos(phi) up_1

The frame stays right-handed (starboard x bow = up). Position parameters are offsets
(east, north) in metres of the camera from the nominal position, in its local frame;
the camera's height does not change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

__all__ = ["ShipPose", "ShipState", "observer_from_enu"]


def observer_from_enu(heading_deg, pitch_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """Rotations (K, 3, 3) with rows starboard, bow, up in ENU for K headings (deg, clockwise from north)."""
    a = np.radians(np.asarray(heading_deg, dtype=float).reshape(-1))
    th, ph = np.radians(float(pitch_deg)), np.radians(float(roll_deg))
    sa, ca = np.sin(a), np.cos(a)
    zero, one = np.zeros_like(a), np.ones_like(a)
    s0 = np.stack([ca, -sa, zero], -1)
    b0 = np.stack([sa, ca, zero], -1)
    u0 = np.stack([zero, zero, one], -1)
    bow = np.cos(th) * b0 + np.sin(th) * u0
    up1 = -np.sin(th) * b0 + np.cos(th) * u0
    star = np.cos(ph) * s0 - np.sin(ph) * up1
    up = np.sin(ph) * s0 + np.cos(ph) * up1
    return np.stack([star, bow, up], axis=1)


@dataclass
class ShipPose:
    """PoseModel of a ship's panoramic camera: ("heading",) or ("heading", "east", "north").

    ``scale`` is the units per search degree: (1, 10, 10) lets the first search level
    (sigma 10 deg) span +-100 m. ``pitch_deg``/``roll_deg`` are the IMU's (fixed, not solved).
    (Not frozen: the PoseModel Protocol declares ``names``, ``units``, ``scale`` as plain attributes;
    they are derived once from ``solve_position`` and ``metres_per_deg``.)
    """

    solve_position: bool = False
    pitch_deg: float = 0.0
    roll_deg: float = 0.0
    metres_per_deg: float = 10.0
    heading_scale: float = 1.0  # heading degrees per search degree (with the position: a narrower heading range)

    names: tuple[str, ...] = field(init=False)
    units: tuple[str, ...] = field(init=False)
    scale: tuple[float, ...] = field(init=False)

    def __post_init__(self):
        pos = self.solve_position
        self.names = ("heading", "east", "north") if pos else ("heading",)
        self.units = ("deg", "m", "m") if pos else ("deg",)
        h = self.heading_scale
        self.scale = (h, self.metres_per_deg, self.metres_per_deg) if pos else (h,)

    def poses(self, params: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Rotations (K, 3, 3) camera_from_local and centres (K, 3) (None without position)."""
        p = np.atleast_2d(np.asarray(params, dtype=float))
        rot = observer_from_enu(p[:, 0], self.pitch_deg, self.roll_deg)
        if not self.solve_position:
            return rot, None
        centres = np.column_stack([p[:, 1], p[:, 2], np.zeros(len(p))])
        return rot, centres


@dataclass(frozen=True)
class ShipState:
    """Where the camera is: WGS84 position, ellipsoidal height of the mirror's viewpoint,
    heading (deg, clockwise from true north) and the IMU's pitch (bow up > 0) and roll
    (starboard down > 0)."""

    lat_deg: float
    lon_deg: float
    height_m: float
    heading_deg: float
    pitch_deg: float = 0.0
    roll_deg: float = 0.0

    def __post_init__(self):
        if not (-90.0 <= self.lat_deg <= 90.0 and -180.0 <= self.lon_deg <= 180.0):
            raise InputError(f"position out of range (lat {self.lat_deg}, lon {self.lon_deg})")
        if not all(math.isfinite(x) for x in (self.height_m, self.heading_deg, self.pitch_deg, self.roll_deg)):
            raise InputError("height, heading, pitch and roll must be finite numbers")
        for name, v in (("pitch", self.pitch_deg), ("roll", self.roll_deg)):
            if abs(v) > 90.0:
                raise InputError(f"--{name} {v:g}: out of range (a ship's {name} is within -90..90 deg)")

    def rotation(self) -> np.ndarray:
        """camera_from_local (3, 3): rows starboard, bow, up (see :mod:`shoreviz.ship.state`)."""
        return observer_from_enu([self.heading_deg], self.pitch_deg, self.roll_deg)[0]

    def as_dict(self) -> dict:
        """JSON form."""
        return {"lat_deg": self.lat_deg, "lon_deg": self.lon_deg, "height_m": self.height_m,
                "heading_deg": self.heading_deg, "pitch_deg": self.pitch_deg, "roll_deg": self.roll_deg}
