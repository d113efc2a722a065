"""Observability (after matching): how well does this photo determine each angle?

At the solution, each matched chart point constrains the pose only across the projected
chart line: moving along a line changes nothing (the aperture problem). With n_i the unit
normal of the projected line at point i and J_i = d(u_i, v_i)/d(yaw, pitch, roll) (px/deg),
the point contributes a_i = n_i . J_i, and the 3 x 3 normal matrix is N = sum a_i a_i^T.
Its eigenvalues and eigenvectors say which combinations of the angles are determined; the
standard deviations are sqrt(diag(s^2 N^-1)), with s^2 the mean squared residual d_min of
the matched points (a point-to-line least-squares fit at the solution), inflated for the
correlation of neighbouring edge pixels (points closer than ``correlation_px`` count as
one), with the quantisation of the final grid step added in quadrature (a uniform error of
one step, step / sqrt(12)), and a systematic floor: an edge bias common to the whole photo
(``systematic_px``) does not average out over points. The std is the precision of the
match given the photo and the chart; the chart's own positional error is not in it.

A straight shoreline makes one eigenvalue (near) zero: the line slides along itself, and the
eigenvector names the undetermined combination. The rule flags a direction as weakly
observable when ``lambda_min / lambda_max`` is below ``min_eigen_ratio`` (calibrated on
simulated straight and curved scenes, see docs/measurements.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..cameras.base import CameraModel, PoseModel
from ..cameras.pose import ATTITUDE, normal_jacobian, pixels_at
from .params import ObservabilityParams
from .score import median


@dataclass(frozen=True, eq=False)
class Observability:
    """The normal matrix at the solution: eigen-decomposition, std and the weak-direction verdict.

    Eigenvectors and std are in search units (the parameter over its ``scale``: degrees for
    the drone); :attr:`std` is in each parameter's own unit.
    """

    n_points: int
    sigma_px: float
    eigenvalues: np.ndarray  # ascending, (px per search unit)^2
    eigenvectors: np.ndarray  # columns, unit, in search units
    std: np.ndarray  # (P,) in the parameters' units, inf where undetermined
    eigen_ratio: float  # lambda_min / lambda_max
    weak: bool
    weakest_words: str = field(default="")
    pose: PoseModel = ATTITUDE
    # (P, P) in the parameters' units: the linearised covariance whose diagonal is std**2 (None: not
    # computed); what the std of other quantities (azimuth, tilt, swing) is mapped from
    covariance: np.ndarray | None = None

    @property
    def std_deg(self) -> np.ndarray:
        """The std of an all-angle pose (the drone's yaw, pitch, roll), degrees."""
        return self.std

    def as_dict(self) -> dict:
        """The JSON form of the ``observability`` object (docs/contracts.md)."""
        def f(x):
            return float(x) if math.isfinite(x) else None

        return {
            "n_points": self.n_points, "sigma_px": f(self.sigma_px),
            "eigenvalues": [f(x) for x in self.eigenvalues],
            "weakest_direction": {n: float(c) for n, c in zip(self.pose.names, self.eigenvectors[:, 0])},
            "eigen_ratio": f(self.eigen_ratio), "weak": self.weak, "weakest": self.weakest_words,
        }

    def std_dict(self) -> dict:
        """The std keyed ``<name>_<unit>`` (None where undetermined)."""
        return {f"{n}_{u}": (float(s) if math.isfinite(s) else None)
                for n, u, s in zip(self.pose.names, self.pose.units, self.std)}


def describe(vec: np.ndarray, names: tuple[str, ...] = ATTITUDE.names) -> str:
    """A unit combination of the parameters (by default yaw, pitch, roll) in words."""
    v = vec / np.linalg.norm(vec)
    if v[np.argmax(np.abs(v))] < 0:
        v = -v
    terms = [f"{c:+.2f} {n}" for n, c in zip(names, v) if abs(c) >= 0.05]
    big = [n for n, c in zip(names, v) if abs(c) >= 0.3]
    if len(big) == 1:
        gist = f"mostly {big[0]}"
    else:
        gist = (", ".join(big[:-1]) + " and " + big[-1]) + " together"
    return f"{' '.join(terms)} ({gist})"


def line_normals(u: np.ndarray, v: np.ndarray, line_id: np.ndarray) -> np.ndarray:
    """Unit normals (N, 2) of the projected polyline at each point (NaN where undefined)."""
    n = len(u)
    nxt = np.minimum(np.arange(n) + 1, n - 1)
    prv = np.maximum(np.arange(n) - 1, 0)
    nxt = np.where(line_id[nxt] == line_id, nxt, np.arange(n))
    prv = np.where(line_id[prv] == line_id, prv, np.arange(n))
    tu, tv = u[nxt] - u[prv], v[nxt] - v[prv]
    norm = np.hypot(tu, tv)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.column_stack([-tv / norm, tu / norm])


def observability(points_enu: np.ndarray, line_id: np.ndarray, camera: CameraModel, at,
                  found: np.ndarray, d_min_px: np.ndarray, params: ObservabilityParams = ObservabilityParams(),
                  grid_step_deg: float = 0.0, pose: PoseModel = ATTITUDE) -> Observability | None:
    """Normal matrix of the pose parameters (yaw, pitch, roll) from the matched points at ``at``.

    ``found``: mask of matched points; ``d_min_px``: their residuals (N,), NaN off-frame;
    ``grid_step_deg``: the last search step (its quantisation enters the std).
    Returns None when too few points are matched.
    """
    m = found & np.isfinite(d_min_px)
    if m.sum() < params.min_points:
        return None
    pts = points_enu[m]
    lid = line_id[m]
    a = np.asarray(at, dtype=float)
    u0, v0 = pixels_at(camera, pose, pts, a)
    nrm = line_normals(u0.astype(float), v0.astype(float), lid)
    jac = normal_jacobian(camera, pose, pts, a, nrm[:, 0], nrm[:, 1], params.step_deg)
    spacing_px = float(median(np.hypot(np.diff(u0), np.diff(v0)))) if len(u0) > 2 else 1.0
    return from_jacobian(jac, d_min_px[m].astype(float), spacing_px, params, grid_step_deg, pose=pose)


def from_jacobian(jac: np.ndarray, res: np.ndarray, spacing_px: float,
                  params: ObservabilityParams = ObservabilityParams(), grid_step_deg: float = 0.0,
                  weights: np.ndarray | None = None, pose: PoseModel = ATTITUDE) -> Observability | None:
    """Observability from a point-to-line Jacobian (n, P) in px per parameter unit and residuals
    (n,) in px. ``grid_step_deg``: the last grid step in search units."""
    scale = np.asarray(pose.scale, dtype=float)
    jac = np.asarray(jac, dtype=float) * scale  # px per search unit: comparable eigenvalues
    ok = np.all(np.isfinite(jac), axis=1) & np.isfinite(res)
    jac, res = jac[ok], res[ok]
    w = np.ones(len(res)) if weights is None else np.asarray(weights, dtype=float)[ok]
    if len(jac) < params.min_points:
        return None
    nmat = jac.T @ (jac * w[:, None])
    ev, evec = np.linalg.eigh(nmat)
    sigma = float(np.sqrt(np.sum(w * res**2) / max(np.sum(w) - jac.shape[1], 1.0)))
    sigma = max(sigma, 0.3)  # edge pixels are quantised: never claim better than ~0.3 px
    ratio = float(ev[0] / ev[-1]) if ev[-1] > 0 else 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_ev = np.where(ev > ev[-1] * 1e-12, 1.0 / ev, np.inf)
    inflation = max(1.0, params.correlation_px / max(spacing_px, 1e-6))
    finite = np.isfinite(inv_ev)
    cov = (evec[:, finite] * inv_ev[finite]) @ evec[:, finite].T * sigma**2 * inflation  # search units
    cov_diag = (evec**2) @ inv_ev * sigma**2 * inflation
    # the systematic floor: a common edge bias of systematic_px moves each angle by about that
    # over the angle's typical sensitivity (rms px/deg of its Jacobian column)
    sens = np.sqrt(np.sum(w[:, None] * jac**2, axis=0) / max(np.sum(w), 1e-12))
    with np.errstate(divide="ignore"):
        floor = np.where(sens > 0, params.systematic_px / sens, np.inf)
    extra = floor**2 + grid_step_deg**2 / 12.0
    std = np.sqrt(cov_diag + extra) * scale
    covariance = None
    if finite.all():  # an undetermined direction has no covariance (its std is inf)
        covariance = (cov + np.diag(extra)) * np.outer(scale, scale)
    weak = ratio < params.min_eigen_ratio
    return Observability(n_points=int(len(jac)), sigma_px=sigma, eigenvalues=ev, eigenvectors=evec,
                         std=std, eigen_ratio=ratio, weak=bool(weak),
                         weakest_words=describe(evec[:, 0], pose.names), pose=pose, covariance=covariance)
