"""The result of ``correct`` and its JSON form (the contract in docs/contracts.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import __version__
from ..cameras import FrameCamera
from ..geo.frames import (
    LocalFrame,
    angles_from_camera_rotation,
    ats_from_camera,
    ats_jacobian,
    camera_from_enu,
    dji_from_paper,
    rotation_angle_deg,
    wrap_deg,
)
from ..geo.projection import ShorePoints
from ..matcher.edges import EdgeMap
from ..matcher.horizon import HorizonFit
from ..matcher.observability import Observability
from ..matcher.refine import Refinement
from ..matcher.search import Iteration
from ..matcher.trust import Trust, mapped_std
from ..sources.chart import Shoreline
from ..sources.metadata import PhotoMetadata
from ..status import Status, Warning_
from .params import CorrectParams
from .shape import ShapeReport
from .structures import StructureModel, StructureWidth


@dataclass(frozen=True)
class Setup:
    """Everything the search needs, resolved from the inputs (all but the photo's pixels)."""

    photo: str
    chart: str
    metadata: PhotoMetadata
    camera: FrameCamera
    frame: LocalFrame
    initial_deg: tuple[float, float, float]
    shore_height_m: float
    shoreline: Shoreline
    points: ShorePoints  # at the initial (chart or nominal) structure widths
    n_in_view: int
    footprint_lonlat: np.ndarray  # (M, 2) ground polygon at the initial angles
    structure_model: StructureModel
    shape: ShapeReport
    warnings: tuple[Warning_, ...]
    timings_s: dict


@dataclass(frozen=True, eq=False)
class CorrectionResult:
    """The outcome of ``correct``: status, trace, answer, diagnostics; :meth:`as_dict` is the JSON."""

    setup: Setup
    status: Status
    iterations: tuple[Iteration, ...]
    corrected_deg: tuple[float, float, float] | None
    warnings: tuple[Warning_, ...]
    timings_s: dict
    edge_map: EdgeMap | None = None
    params: CorrectParams | None = None
    observability: Observability | None = None
    refinement: Refinement | None = None
    points: ShorePoints | None = None  # the chart points of the answer (structure sides at their final widths)
    structures: tuple[StructureWidth, ...] = ()  # final structure widths
    width_history: tuple[tuple[StructureWidth, ...], ...] = ()  # widths after each estimate
    trust: Trust | None = None  # valley widths, the runner-up, the honest std (shoreviz/matcher/trust.py)
    horizon: HorizonFit | None = None  # the sea horizon, where it was in view (shoreviz/matcher/horizon.py)

    @property
    def correction_deg(self) -> tuple[float, float, float] | None:
        """corrected - initial, yaw wrapped to -180..180."""
        if self.corrected_deg is None:
            return None
        return difference_deg(self.corrected_deg, self.setup.initial_deg)

    @property
    def exit_code(self) -> int:
        """The command's exit code (docs/contracts.md): 0 with a correction, 3 without."""
        return Status(self.status).exit_code

    @property
    def std_ats_deg(self) -> tuple[float, float, float] | None:
        """The honest std as azimuth, tilt and swing (deg): the paper's yaw and roll of an oblique
        camera are nearly one rotation, and their std says little on its own (docs/conventions.md)."""
        if self.corrected_deg is None or self.observability is None or self.params is None:
            return None
        a = self.corrected_deg
        ru = self.trust.ambiguity.runner_up if self.trust is not None else None
        diff = None
        if ru is not None:
            d = np.subtract(ats_from_camera(camera_from_enu(*ru)), ats_from_camera(camera_from_enu(*a)))
            diff = np.array([float(wrap_deg(d[0])), d[1], float(wrap_deg(d[2]))])
        std = mapped_std(self.trust, self.observability, ats_jacobian(*a), diff, self.params.trust)
        return None if std is None else (float(std[0]), float(std[1]), float(std[2]))

    def as_dict(self) -> dict:
        """The JSON contract (docs/contracts.md, "correct")."""
        s = self.setup
        out = {
            "photo": s.photo,
            "photo_bytes": s.metadata.file_size_bytes,
            "chart": s.chart,
            "status": str(self.status),
            "initial": _angles(s.initial_deg),
            "corrected": _angles(self.corrected_deg),
            "correction": _angles(self.correction_deg),
            "corrected_gimbal": _angles(dji_from_paper(*self.corrected_deg) if self.corrected_deg else None),
            "corrected_ats": _ats(self.corrected_deg),
            "correction_rotation_deg": (rotation_angle_deg(camera_from_enu(*s.initial_deg),
                                                           camera_from_enu(*self.corrected_deg))
                                        if self.corrected_deg else None),
            "iterations": [it.as_dict() for it in self.iterations],
            "warnings": [w.as_dict() for w in self.warnings],
            "timings_s": {k: round(v, 4) for k, v in self.timings_s.items()},
            "position": {"lat_deg": s.frame.lat_deg, "lon_deg": s.frame.lon_deg, "alt_m": s.frame.h_m},
            "frame": s.frame.frame,
            "shore_height_m": s.shore_height_m,
            "camera": {"width_px": s.camera.width_px, "height_px": s.camera.height_px,
                       "fx_px": s.camera.fx_px, "fy_px": s.camera.fy_px, "cx_px": s.camera.cx_px,
                       "cy_px": s.camera.cy_px, "k1": s.camera.k1, "k2": s.camera.k2, "p1": s.camera.p1,
                       "p2": s.camera.p2, "k3": s.camera.k3, "r_nom_deg": s.camera.r_nom_deg,
                       "image_is_undistorted": s.camera.image_is_undistorted},
            "shoreline": {"features": list(s.shoreline.requested), "n_lines": len(s.shoreline.features),
                          "n_points": len(s.points), "n_in_view": s.n_in_view,
                          "spacing_m": s.points.spacing_m,
                          "structure_model": str(self.params.structures) if self.params else None},
            "structures": [w.as_dict() for w in self.structures],
            "shape": s.shape.as_dict(),
            "std_deg": self.observability.std_dict() if self.observability else None,
            "std_ats_deg": _std_ats(self.std_ats_deg),
            "observability": self.observability.as_dict() if self.observability else None,
            "refinement": self.refinement.as_dict() if self.refinement else None,
            "trust": self.trust.as_dict() if self.trust else None,
            "horizon": _horizon(self.horizon),
            "edges": ({"source": self.edge_map.source, "land_side_agreement": self.edge_map.land_side_agreement,
                       "canny_thresholds": (list(self.edge_map.canny_thresholds)
                                            if self.edge_map.canny_thresholds is not None else None)}
                      if self.edge_map is not None else None),
            "method": str(self.params.search.method) if self.params else None,
            "version": __version__,
        }
        return out


def _horizon(h: HorizonFit | None) -> dict | None:
    """The horizon's measures and, where it is sharp, the camera's angles it gives (its azimuth is
    the start's: the horizon does not fix it)."""
    if h is None:
        return None
    out = h.as_dict()
    if h.sharp:
        angles = angles_from_camera_rotation(h.rotation)
        out["angles"] = _angles(angles)
        out["ats"] = _ats(angles)
    return out


def _std_ats(s) -> dict | None:
    if s is None:
        return None
    return {k: (float(x) if np.isfinite(x) else None) for k, x in zip(("azimuth_deg", "tilt_deg", "swing_deg"), s)}


def _ats(a) -> dict | None:
    """Azimuth (of the optical axis, from true north), tilt (from the nadir) and swing of paper angles."""
    if a is None:
        return None
    az, tilt, swing = ats_from_camera(camera_from_enu(*a))
    return {"azimuth_deg": az, "tilt_deg": tilt, "swing_deg": swing}


def _angles(a) -> dict | None:
    if a is None:
        return None
    return {"yaw_deg": float(a[0]), "pitch_deg": float(a[1]), "roll_deg": float(a[2])}


def difference_deg(a, b) -> tuple[float, float, float]:
    """a - b of two (yaw, pitch, roll) triples, yaw wrapped to -180..180."""
    return (float(wrap_deg(a[0] - b[0])), float(a[1] - b[1]), float(a[2] - b[2]))
