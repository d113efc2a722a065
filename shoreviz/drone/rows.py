"""Rows of parallel structures: the answer half a spacing over, with the widths fitted to the gaps.

A row of equal piers charted as lines without a width (a marina's finger piers) has an alias the
trust decision's runner-up search cannot see: each charted pier on the water between two real
piers, its width fitted (:class:`~shoreviz.drone.structures.WidthFit`) to the gap, its two sides on
the facing edges of two neighbours. Only the row's ends tell the two apart. The runner-up search
scores its seeds with the answer's widths, with which the other pose matches poorly, so the trust
decision finds no runner-up and says ``ok`` (``benchmarks/calibrate_trust.py --seed 5``, scene 54:
0.85 deg off; docs/background/trust.md, "New seeds").

:func:`check_row_alias` tries the other hypothesis where the photo fitted the widths of a row:
from the answer moved so that the chart moves half the row's spacing across it (both ways), a
short search with the widths fitted again, as the main search fits them. When that answer matches
at least ``ambiguous_ratio`` of the answer's share (each with its own widths), it is the runner-up,
and the decision is taken again with it.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..cameras import ATTITUDE, FrameCamera, pixels_at
from ..geo.frames import wrap_deg
from ..matcher.edges import EdgeMap
from ..matcher.search import search
from ..matcher.trust import Cost, Trust, decide, in_photo, thinned
from ..status import Status
from .params import CorrectParams
from .structures import StructureModel, StructureWidth, WidthFit

MIN_ROW = 3  # structures of a row (parallel, widths from the photo)
PARALLEL_DEG = 10.0  # the most two structures of a row may differ in direction


def row_shift_m(model: StructureModel, widths: tuple[StructureWidth, ...]) -> tuple[np.ndarray, float] | None:
    """The row's unit horizontal normal (2,) and half its median spacing (m), for the largest group of
    at least MIN_ROW parallel structures whose widths come from the photo; None without one."""
    dirs, cents = [], []
    for s, w in zip(model.structures, widths):
        c = np.asarray(s.centre_enu, dtype=float)[:, :2]
        if w.source != "photo" or len(c) < 2:
            continue
        d = c[-1] - c[0]
        if not np.linalg.norm(d) > 0:
            continue
        dirs.append(d / np.linalg.norm(d))
        cents.append(c.mean(axis=0))
    best: list[int] = []
    cos = math.cos(math.radians(PARALLEL_DEG))
    for d in dirs:
        group = [j for j, e in enumerate(dirs) if abs(float(np.dot(d, e))) >= cos]
        if len(group) > len(best):
            best = group
    if len(best) < MIN_ROW:
        return None
    ref = dirs[best[0]]
    d = np.mean([dirs[j] * np.sign(float(np.dot(dirs[j], ref))) for j in best], axis=0)  # one sense for all
    n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    pos = np.sort([float(np.dot(cents[j], n)) for j in best])
    gaps = np.diff(pos)
    gaps = gaps[gaps > 0.1]
    if not len(gaps):
        return None
    return n, 0.5 * float(np.median(gaps))


def _seed(camera: FrameCamera, pts: np.ndarray, answer, shift_en: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """The angles (deg) that move the pixels of ``pts`` as the answer would see them moved by
    ``shift_en`` (m): a least-squares step on the pixels' derivatives at the answer."""
    a = np.asarray(answer, dtype=float)
    moved = pts.copy()
    moved[:, :2] += shift_en
    u0, v0 = pixels_at(camera, ATTITUDE, pts, a)
    u1, v1 = pixels_at(camera, ATTITUDE, moved, a)
    cols = []
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        up, vp = pixels_at(camera, ATTITUDE, pts, a + e)
        um, vm = pixels_at(camera, ATTITUDE, pts, a - e)
        cols.append(np.concatenate([(up - um), (vp - vm)]).astype(float) / (2 * h))
    jac = np.stack(cols, axis=1)
    target = np.concatenate([u1 - u0, v1 - v0]).astype(float)
    ok = np.isfinite(jac).all(axis=1) & np.isfinite(target)
    if ok.sum() < 6:
        return a
    step = np.linalg.lstsq(jac[ok], target[ok], rcond=None)[0]
    return a + step


def _share(points_enu: np.ndarray, camera: FrameCamera, edge_map: EdgeMap, answer, radius_px: float,
           max_points: int) -> float:
    """The matched share 1 - S / (n l^2) of the points in the photo at ``answer``, as the trust's cost
    scores it (evenly thinned to ``max_points``)."""
    pts = np.asarray(points_enu, dtype=np.float32)
    sel = np.flatnonzero(in_photo(pts, camera, ATTITUDE, answer, edge_map.distance_px.shape)[2])
    if len(sel) < 20:
        return 0.0
    sel = thinned(sel, max_points)
    return Cost(pts[sel], camera, edge_map.distance_px, radius_px).share(np.asarray(answer, dtype=float))


def check_row_alias(model: StructureModel, widths: tuple[StructureWidth, ...], points_enu: np.ndarray,
                    camera: FrameCamera, edge_map: EdgeMap, answer, trust: Trust, gsd_m: float,
                    params: CorrectParams) -> Trust:
    """``trust`` decided again with the row's alias as the runner-up where it matches at least
    ``ambiguous_ratio`` of the answer's share; ``trust`` as it is otherwise (no row, not ok)."""
    row = row_shift_m(model, widths) if trust.status == Status.OK else None
    if row is None:
        return trust
    t0 = time.perf_counter()
    try:
        return _against_alias(model, widths, points_enu, camera, edge_map, answer, trust, gsd_m, params, *row)
    finally:
        trust.timings_s["row_alias"] = time.perf_counter() - t0


def _against_alias(model: StructureModel, widths: tuple[StructureWidth, ...], points_enu: np.ndarray,
                   camera: FrameCamera, edge_map: EdgeMap, answer, trust: Trust, gsd_m: float,
                   params: CorrectParams, normal: np.ndarray, half: float) -> Trust:
    """:func:`check_row_alias` for a row with this normal and half-spacing."""
    centres = np.concatenate([s.centre_enu for s, w in zip(model.structures, widths) if w.source == "photo"])
    centres = np.asarray(centres, dtype=float)
    tp = params.trust
    ans = np.asarray(answer, dtype=float)
    share_ans = trust.ambiguity.best_share  # the answer's share on these points at this radius, as _share scores it
    sp = dataclasses.replace(params.search, sigma_max_deg=max(0.25, 4.0 * camera.r_nom_deg), keep_best=2)
    best = None
    for sign in (1.0, -1.0):
        fit = WidthFit(model, camera, edge_map.distance_px, gsd_m, params.widths)
        start = _seed(camera, centres, ans, sign * half * normal)
        last = None
        for it in search(fit.points().enu_m, camera, edge_map, tuple(map(float, start)), sp,
                         uncertainty_px=fit.points().uncertainty_m / gsd_m, refit=fit, pose=ATTITUDE):
            last = it
        if last is None:
            continue
        alt = np.asarray(last.best, dtype=float)
        share = _share(fit.points().enu_m, camera, edge_map, alt, trust.radius_px, tp.max_points)
        ratio = share / share_ans if share_ans > 0 else 0.0
        if best is None or ratio > best[1]:
            best = (alt, ratio, share)
    if best is None or best[1] < tp.ambiguous_ratio or best[1] <= trust.ambiguity.runner_up_ratio:
        return trust
    alt, ratio, share = best
    diff = alt - ans
    diff[0] = float(wrap_deg(diff[0]))
    disp = Cost(np.asarray(points_enu, dtype=np.float32), camera, edge_map.distance_px,
                trust.radius_px).displacement_px(alt, ans)
    if not disp > max(tp.distinct_px, tp.distinct_radii * trust.radius_px):
        return trust
    status, reasons, std = decide([v.halfwidth_deg for v in trust.valleys], [v.direction for v in trust.valleys],
                                  ratio, diff, trust.match_share, trust.linearised_std, tp,
                                  metrics=[v.metric for v in trust.valleys])
    amb = dataclasses.replace(trust.ambiguity, runner_up=tuple(map(float, alt)), runner_up_ratio=float(ratio),
                              best_share=float(share_ans), runner_up_share=float(share), displacement_px=float(disp),
                              source=f"a row of parallel structures half a spacing ({half:.1f} m) over, "
                                     "widths fitted again")
    return dataclasses.replace(trust, status=status, reasons=reasons, std=std, ambiguity=amb)
