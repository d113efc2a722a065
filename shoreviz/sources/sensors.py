"""Approximate cameras of DJI models whose photos carry no calibration (no DewarpData).

Focal length and sensor width (mm) from the makers' published specifications; the focal
length in pixels is ``f_mm / sensor_width_mm * image width``, the principal point the image
centre, no distortion. Such a camera is flagged as approximate (warning
``approximate_camera``): a few per cent of focal length scale the projected shoreline about
the image centre, which no angle absorbs. A calibration (``--camera FILE``) always wins.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SENSORS", "Sensor", "sensor_for"]


@dataclass(frozen=True)
class Sensor:
    """A camera model's lens focal length and sensor width."""

    model: str
    focal_mm: float
    sensor_width_mm: float

    def focal_px(self, width_px: int) -> float:
        """The focal length in pixels for an image ``width_px`` wide (the full sensor width)."""
        return self.focal_mm / self.sensor_width_mm * width_px


SENSORS = {s.model: s for s in (
    Sensor("FC220", 4.73, 6.17),   # Mavic Pro, 1/2.3"
    Sensor("FC300S", 3.61, 6.17),  # Phantom 3 Professional
    Sensor("FC300X", 3.61, 6.17),  # Phantom 3 Advanced
    Sensor("FC330", 3.61, 6.17),   # Phantom 4
    Sensor("FC350", 3.61, 6.17),   # Inspire 1, Zenmuse X3
    Sensor("FC6310", 8.8, 13.2),   # Phantom 4 Pro, 1"
    Sensor("FC6310S", 8.8, 13.2),  # Phantom 4 Pro V2
    Sensor("FC6310R", 8.8, 13.2),  # Phantom 4 RTK (the paper's)
    Sensor("L1D-20c", 10.26, 13.2),  # Mavic 2 Pro, 1"
)}


def sensor_for(make: str | None, model: str | None) -> Sensor | None:
    """The table's entry for a DJI photo's EXIF make and model, or None."""
    if not model or (make or "DJI").strip().upper() != "DJI":
        return None
    return SENSORS.get(model.strip())
