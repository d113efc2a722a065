"""The sea horizon as a feature: find the sea-sky boundary near the predicted horizon, tell a
sharp horizon from a haze line, and fit the two angles it fixes.

The horizon is the set of directions at elevation ``-dip`` (:mod:`shoreviz.geo.horizon`). Along
the predicted line (at the start pose) the image is sampled across the line, ``+-search_deg``,
after a blur of ``blur_deg`` (angular units, so the measures do not depend on the lens); the
strongest step in each profile is the boundary there. Three measures decide whether it is the
horizon:

* ``contrast``: the step between the mean grey ``flank_deg`` above and below it, / 255;
* ``gradient_per_deg``: the steepest slope of the step (grey levels per degree);
* ``residual_iqr_deg``: after the fit, the spread of the boundary's elevations about the
  fitted horizon (a true horizon is one level line; a haze edge wanders).

A boundary that fails any of them is *not* the horizon and decides nothing (at Narrabeen the
visible haze edge lies 0.5-1.2 deg below the true horizon; the tower frames at Duck show a sharp
one). A sharp one fixes the camera's rotation about the two axes that move the horizon: the
fit is a robust Gauss-Newton over small rotations about the camera's image-right axis (tilt)
and optical axis (swing) around the start; the rotation about the vertical slides the horizon
along itself and is left as it was.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..cameras.base import CameraModel
from ..geo.frames import ats_from_camera
from ..geo.horizon import DEFAULT_REFRACTION, horizon_dip_deg, horizon_points_enu
from .params import HorizonParams
from .score import median

__all__ = [
    "HorizonFit", "HorizonParams", "fit_horizon", "horizon_disagreement_deg", "predicted_horizon_px",
    "rotate_about_camera_axes", "tilt_swing_between",
]


@dataclass(frozen=True)
class HorizonFit:
    """What the horizon said: the measures, whether it is sharp, and the rotation it fixes."""

    dip_deg: float
    n_profiles: int
    contrast: float
    gradient_per_deg: float
    residual_iqr_deg: float
    sharp: bool
    reason: str  # why it is not sharp ("" when it is)
    tilt_deg: float  # the correction about the image-right axis
    swing_deg: float  # about the optical axis
    std_deg: tuple[float, float]
    rotation: np.ndarray  # camera_from_local with the correction applied
    boundary_u_px: np.ndarray
    boundary_v_px: np.ndarray

    def as_dict(self) -> dict:
        """JSON form."""
        return {"dip_deg": self.dip_deg, "n_profiles": self.n_profiles, "contrast": round(self.contrast, 4),
                "gradient_per_deg": round(self.gradient_per_deg, 1),
                "residual_iqr_deg": round(self.residual_iqr_deg, 4), "sharp": self.sharp, "reason": self.reason,
                "tilt_correction_deg": self.tilt_deg, "swing_correction_deg": self.swing_deg,
                "std_deg": {"tilt": self.std_deg[0], "swing": self.std_deg[1]}}


def _axis_rotation(axis: int, angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    r = np.eye(3)
    i, j = [k for k in range(3) if k != axis]
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def rotate_about_camera_axes(rotation: np.ndarray, tilt_deg: float, swing_deg: float) -> np.ndarray:
    """camera_from_local turned by ``tilt_deg`` about the camera's image-right axis and ``swing_deg``
    about its optical axis (camera coordinates ``c' = E c``)."""
    e = _axis_rotation(0, math.radians(tilt_deg)) @ _axis_rotation(2, math.radians(swing_deg))
    return e @ np.asarray(rotation, dtype=float)


def predicted_horizon_px(camera: CameraModel, rotation: np.ndarray, height_above_water_m: float,
                         refraction_k: float = DEFAULT_REFRACTION, margin_px: float = 0.0
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (u, v) of the predicted horizon on the image (or within ``margin_px`` of it), in
    azimuth order."""
    pts = horizon_points_enu(height_above_water_m, refraction_k).astype(np.float64)
    u, v = camera.project(pts, np.asarray(rotation, dtype=float)[None])
    u, v = u[0].astype(float), v[0].astype(float)
    on = camera.in_frame(u, np.clip(v, 0.0, None), margin_px=0.0) & (v > -margin_px)
    w, h = _size(camera)
    on &= (v < h - 1 + margin_px)
    return u[on], v[on]


def _size(camera: CameraModel) -> tuple[int, int]:
    return int(camera.width_px), int(camera.height_px)  # type: ignore[attr-defined]


def _profiles(blurred: np.ndarray, u: np.ndarray, v: np.ndarray, nu: np.ndarray, nv: np.ndarray,
              half_px: int) -> np.ndarray:
    """Grey levels (P, 2 half + 1) along the normals (nu, nv) through (u, v), bilinear."""
    import cv2  # OpenCV on first use (the CLI starts without it)

    t = np.arange(-half_px, half_px + 1, dtype=np.float32)
    mu = (u[:, None] + nu[:, None] * t[None]).astype(np.float32)
    mv = (v[:, None] + nv[:, None] * t[None]).astype(np.float32)
    return cv2.remap(blurred, mu, mv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=-1.0)


def _elevation_deg(camera: CameraModel, rotation: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    rays = camera.ray(u, v)  # (N, 3) in the camera frame
    enu = rays @ np.asarray(rotation, dtype=float)  # R^T c for each row
    return np.degrees(np.arcsin(np.clip(enu[:, 2] / np.linalg.norm(enu, axis=1), -1.0, 1.0)))


def fit_horizon(grey: np.ndarray, camera: CameraModel, rotation: np.ndarray, height_above_water_m: float,
                px_per_deg: float, params: HorizonParams = HorizonParams()) -> HorizonFit | None:
    """The sea-sky boundary near the horizon predicted at ``rotation`` (camera_from_local), its
    measures and, from it, the tilt and swing corrections; None when the predicted horizon is not
    in view (or too little of it).

    Two passes: ``+-search_deg`` about the prediction, then ``+-refine_deg`` about the first
    fit (the corrections are the sum of both, from ``rotation``). The first pass keeps up to
    ``n_candidates`` steps in each profile and takes the level line most of them lie on
    (:func:`_consensus`): in a wide window the strongest step is often another one (a caption bar,
    the skyline of the houses behind a beach, a cloud bank). The second, in its narrow window,
    takes the strongest step of every profile and judges the boundary on all of them."""
    import cv2  # OpenCV on first use (the CLI starts without it)

    img = cv2.GaussianBlur(np.asarray(grey, dtype=np.float32), (0, 0), max(params.blur_deg * px_per_deg, 0.7))
    first = _one_pass(img, camera, rotation, height_above_water_m, px_per_deg, params, params.search_deg,
                      consensus=True)
    if first is None:
        return first
    second = _one_pass(img, camera, first.rotation, height_above_water_m, px_per_deg, params, params.refine_deg)
    if second is None:  # the first pass judged only the steps on its line: not enough to call it sharp
        return dataclasses.replace(first, sharp=False, reason="no boundary near the first pass's line")
    r = second.rotation
    return dataclasses.replace(second, tilt_deg=first.tilt_deg + second.tilt_deg,
                               swing_deg=first.swing_deg + second.swing_deg, rotation=r)


def _one_pass(img: np.ndarray, camera: CameraModel, rotation: np.ndarray, height_above_water_m: float,
              px_per_deg: float, params: HorizonParams, search_deg: float, consensus: bool = False
              ) -> HorizonFit | None:
    dip = horizon_dip_deg(height_above_water_m, params.refraction_k)
    half = int(math.ceil((search_deg + params.flank_deg) * px_per_deg))
    u, v = predicted_horizon_px(camera, rotation, height_above_water_m, params.refraction_k,
                                margin_px=search_deg * px_per_deg)
    if len(u) < params.min_profiles:
        return None
    pick = np.linspace(0, len(u) - 1, min(params.n_profiles, len(u))).round().astype(int)
    u, v = u[pick], v[pick]
    tu, tv = np.gradient(u), np.gradient(v)
    norm = np.hypot(tu, tv) + 1e-12
    nu, nv = -tv / norm, tu / norm  # across the line; pointing down the image when the line runs left to right
    flip = nv < 0
    nu[flip], nv[flip] = -nu[flip], -nv[flip]
    prof = _profiles(img, u, v, nu, nv, half)
    flank = max(1, int(round(params.flank_deg * px_per_deg)))
    grad = _steps(prof, px_per_deg, flank)
    cand = _candidates(grad, params.n_candidates if consensus else 1)  # (P, K) sample indices, -1: none
    t = np.where(cand >= 0, cand - half, 0).astype(float)
    cu, cv = u[:, None] + nu[:, None] * t, v[:, None] + nv[:, None] * t
    col = strongest = np.where(cand[:, 0] >= 0, 0, -1)
    if consensus:  # the wide first window may hold other steps: the level line most profiles have a step on
        col = _consensus(camera, rotation, cu, cv, cand >= 0, -dip, params.max_residual_iqr_deg, search_deg)
        if np.count_nonzero(col >= 0) < params.min_profiles:  # no level line: the strongest steps
            col = strongest
    rows = np.flatnonzero(col >= 0)
    if len(rows) < params.min_profiles:
        return None
    k = cand[rows, col[rows]]
    bu, bv = cu[rows, col[rows]], cv[rows, col[rows]]
    above = np.array([prof[i, j - flank:j - flank // 3].mean() for i, j in zip(rows, k)])
    below = np.array([prof[i, j + flank // 3 + 1:j + flank + 1].mean() for i, j in zip(rows, k)])
    contrast = np.abs(above - below) / 255.0
    peak = grad[rows, k]
    tilt, swing, std, resid = _fit(camera, rotation, bu, bv, -dip)
    iqr = float(np.subtract(*np.percentile(resid, [75, 25]))) if len(resid) else math.inf
    med_c, med_g = float(median(contrast)), float(median(peak))
    reasons = []
    if med_c < params.min_contrast:
        reasons.append(f"contrast {med_c:.3f} < {params.min_contrast:g}")
    if med_g < params.min_gradient_per_deg:
        reasons.append(f"gradient {med_g:.0f} < {params.min_gradient_per_deg:g} grey levels per deg")
    if iqr > params.max_residual_iqr_deg:
        reasons.append(f"the boundary wanders: residual IQR {iqr:.3f} > {params.max_residual_iqr_deg:g} deg")
    return HorizonFit(dip, int(len(bu)), med_c, med_g, iqr, not reasons, "; ".join(reasons), tilt, swing, std,
                      rotate_about_camera_axes(rotation, tilt, swing), bu, bv)


def _steps(prof: np.ndarray, px_per_deg: float, flank: int) -> np.ndarray:
    """The darkening down each profile (grey levels per deg), -1 where a step lacks image content
    a flank either side of it (off the image the profiles hold -1)."""
    valid = prof >= 0
    # sky over sea: the grey level falls down the profile at the horizon (daylight: the sky is brighter
    # than the water under it); a bright line below (surf, a beach) or a dark banner above (a camera's
    # caption bar) steps the other way
    grad = -np.gradient(prof, axis=1) * px_per_deg
    ok = valid.copy()
    ok[:, :flank] = False
    ok[:, -flank - 1:] = False
    for d in range(1, flank + 1):
        ok[:, d:] &= valid[:, :-d]
        ok[:, :-d] &= valid[:, d:]
    grad[~ok] = -1.0
    return grad


def _candidates(grad: np.ndarray, n: int) -> np.ndarray:
    """(P, n) sample indices of the ``n`` strongest darkening steps of each profile (local maxima of
    ``grad``, strongest first), -1 where a profile has fewer."""
    if n == 1:
        k = np.argmax(grad, axis=1)
        return np.where(grad[np.arange(len(k)), k] > 0, k, -1)[:, None]
    g = grad.copy()
    inner = (g[:, 1:-1] > g[:, :-2]) & (g[:, 1:-1] >= g[:, 2:]) & (g[:, 1:-1] > 0)
    peaks = np.full_like(g, -1.0)
    peaks[:, 1:-1][inner] = g[:, 1:-1][inner]
    order = np.argsort(-peaks, axis=1)[:, :n]
    return np.where(np.take_along_axis(peaks, order, axis=1) > 0, order, -1)


def _residuals(camera: CameraModel, rotation: np.ndarray, u: np.ndarray, v: np.ndarray, target_deg: float,
               x: np.ndarray, h: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The boundary's elevations minus ``target_deg`` at the (tilt, swing) correction ``x``, and their
    (N, 2) derivatives (forward differences of ``h`` deg)."""
    r0 = _elevation_deg(camera, rotate_about_camera_axes(rotation, *x), u, v) - target_deg
    jac = np.column_stack([(_elevation_deg(camera, rotate_about_camera_axes(rotation, *(x + h * e)), u, v)
                            - target_deg - r0) / h for e in np.eye(2)])
    return r0, jac


def _consensus(camera: CameraModel, rotation: np.ndarray, u: np.ndarray, v: np.ndarray, has: np.ndarray,
               target_deg: float, tol_deg: float, bound_deg: float, n_pairs: int = 600) -> np.ndarray:
    """For each profile, which of its candidate steps (columns of ``u``, ``v``: (P, K), ``has`` where
    there is one) lies on the level line most profiles reach: (P,) column, -1 for a profile off it.

    Hypotheses are the (tilt, swing) of pairs of candidates in two profiles, linearised about
    ``rotation`` and within ``+-bound_deg`` of it (the search window); each is scored by the profiles
    with a candidate within ``tol_deg`` of its line; on each of those, the nearest candidate."""
    p_n, k_n = u.shape
    strongest = np.where(has[:, 0], 0, -1)  # the answer without a line: each profile's strongest step
    flat = np.flatnonzero(has.ravel())
    if len(flat) < 3:
        return strongest
    r0f, jacf = _residuals(camera, rotation, u.ravel()[flat], v.ravel()[flat], target_deg, np.zeros(2))
    r0 = np.full(p_n * k_n, np.nan)
    jac = np.zeros((p_n * k_n, 2))
    r0[flat], jac[flat] = r0f, jacf
    rng = np.random.default_rng(0)  # deterministic: the same photo gives the same answer
    i, j = flat[rng.integers(0, len(flat), n_pairs)], flat[rng.integers(0, len(flat), n_pairs)]
    i, j = i[i // k_n != j // k_n], j[i // k_n != j // k_n]
    a = np.stack([jac[i], jac[j]], axis=1)  # (H, 2, 2)
    b = -np.stack([r0[i], r0[j]], axis=1)
    ok = np.abs(np.linalg.det(a)) > 1e-9
    if not ok.any():
        return strongest
    x = np.linalg.solve(a[ok], b[ok][..., None])[..., 0]  # (H', 2)
    x = x[np.all(np.abs(x) <= bound_deg, axis=1)]
    if not len(x):
        return strongest
    resid = np.abs(r0[None, :] + x @ jac.T).reshape(len(x), p_n, k_n)  # NaN where no candidate
    near = np.nan_to_num(resid, nan=np.inf)
    score = (near.min(axis=2) < tol_deg).sum(axis=1)
    best = near[int(np.argmax(score))]
    col = np.argmin(best, axis=1)
    return np.where(best[np.arange(p_n), col] < tol_deg, col, -1)


def _fit(camera: CameraModel, rotation: np.ndarray, u: np.ndarray, v: np.ndarray, target_deg: float,
         iterations: int = 8) -> tuple[float, float, tuple[float, float], np.ndarray]:
    """Robust Gauss-Newton: the (tilt, swing) that put the boundary at elevation ``target_deg``."""
    x = np.zeros(2)
    w = np.ones(len(u))
    for _ in range(iterations):
        r0, jac = _residuals(camera, rotation, u, v, target_deg, x)
        scale = 1.4826 * median(np.abs(r0 - median(r0))) + 1e-6
        w = 1.0 / np.maximum(1.0, np.abs(r0) / (2.5 * scale))  # Huber
        a = jac.T @ (jac * w[:, None])
        try:
            step = np.linalg.solve(a, -(jac.T @ (w * r0)))
        except np.linalg.LinAlgError:
            break
        x += step
        if np.abs(step).max() < 1e-5:
            break
    resid = _elevation_deg(camera, rotate_about_camera_axes(rotation, *x), u, v) - target_deg
    s2 = float(np.sum(w * resid ** 2) / max(1, len(resid) - 2))
    try:
        cov = s2 * np.linalg.inv(jac.T @ (jac * w[:, None]))
        std = (float(math.sqrt(max(cov[0, 0], 0.0))), float(math.sqrt(max(cov[1, 1], 0.0))))
    except np.linalg.LinAlgError:
        std = (math.inf, math.inf)
    return float(x[0]), float(x[1]), std, resid


def tilt_swing_between(rotation: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(tilt, swing) by which ``rotation`` differs from ``reference`` (both camera_from_local), in
    deg: the two angles a horizon fixes, as azimuth/tilt/swing's tilt and swing.

    A level horizon is the same for every azimuth, so it fixes the optical axis's tilt from the
    nadir and the swing about that axis from the vertical plane through it, and nothing else.
    (A difference about the camera's own axes would mix in the azimuth: a camera looking
    ``d`` deg below the horizon turned by ``a`` deg in azimuth turns by ``a sin d`` about its
    optical axis, which a horizon cannot see.)"""
    _, t, s = ats_from_camera(np.asarray(rotation, dtype=float))
    _, t0, s0 = ats_from_camera(np.asarray(reference, dtype=float))
    return float(t - t0), float((s - s0 + 180.0) % 360.0 - 180.0)


def horizon_disagreement_deg(fit: HorizonFit, rotation: np.ndarray) -> tuple[float, float]:
    """(tilt, swing) by which ``rotation`` (camera_from_local) differs from the horizon's."""
    return tilt_swing_between(rotation, fit.rotation)
