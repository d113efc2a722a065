"""The halves of a one-parameter answer (``shoreviz.matcher.trust.halves``, ``halves_disagree``).

A heading rests on the places where the chart line crosses the bearing. When one part of the line
is found off its chart position (land sloping up behind the water line, a low spit), the answer
follows it with a valley as narrow as a right one's: an independent renderer gave `ok` answers
0.24-0.75 deg off that way. Here two groups of radial chart lines (piers seen end on: strong about
the heading) are drawn into the edge image at headings 0.5 deg apart, and the answer between them
is judged; drawn at one heading, the halves agree.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from shoreviz.cameras.mirror import MirrorCamera
from shoreviz.cameras.pose import pixels_at
from shoreviz.matcher.params import TrustParams
from shoreviz.matcher.trust import Cost, decide, halves
from shoreviz.ship.state import ShipPose
from shoreviz.status import Status

CAM = MirrorCamera(0.0281, 0.0234, 2252.0, 1600, 1600)
POSE = ShipPose()
TRUST = TrustParams(tolerance_deg=0.15, walk_rises=4.0)  # the ship's


def _group(bearings_deg):
    """Radial lines 800-1600 m out at these bearings, at the water 15 m below the camera (ENU)."""
    pts = []
    for b in np.radians(bearings_deg):
        r = np.linspace(800.0, 1600.0, 60)
        pts.append(np.column_stack([r * np.sin(b), r * np.cos(b), np.full_like(r, -15.0)]))
    return np.vstack(pts)


A, B = _group(np.arange(30.0, 61.0, 6.0)), _group(np.arange(200.0, 231.0, 6.0))


def _field(heading_a, heading_b):
    """The distance to the edges of both groups drawn at their own headings."""
    img = np.full((CAM.height_px, CAM.width_px), 255, np.uint8)
    for pts, h in ((A, heading_a), (B, heading_b)):
        u, v = pixels_at(CAM, POSE, pts.astype(np.float32), np.array([h]))
        for k in range(0, len(u), 60):
            line = np.round(np.column_stack([u[k:k + 60], v[k:k + 60]]) * 16).astype(np.int32)
            cv2.polylines(img, [line], False, 0, 1, cv2.LINE_AA, shift=4)
    return cv2.distanceTransform((img > 127).astype(np.uint8), cv2.DIST_L2, 5).astype(np.float32)


def _halves(heading_a, heading_b, answer):
    cost = Cost(np.vstack([A, B]), CAM, _field(heading_a, heading_b), 1.5, POSE)
    return halves(cost, np.array([answer]), TRUST)


def test_halves_drawn_apart_leave_the_answer_between_them_off_both_floors():
    h = _halves(40.0, 40.5, 40.25)
    assert h is not None and len(h) == 2
    assert sorted(np.sign(h)) == [-1.0, 1.0] and np.all(np.abs(h) > TRUST.tolerance_deg), h
    assert np.all(np.abs(np.abs(h) - 0.25) < 0.08), h


def test_halves_drawn_at_one_heading_agree_at_it():
    h = _halves(40.0, 40.0, 40.0)
    assert h is not None and np.all(np.abs(h) <= 0.02), h


def test_halves_are_measured_for_one_parameter_only():
    cost = Cost(np.vstack([A, B]), CAM, _field(40.0, 40.0), 1.5, ShipPose(True))
    assert halves(cost, np.array([40.0, 0.0, 0.0]), TRUST) is None


@pytest.mark.parametrize("offsets, status", [((0.25, -0.25), Status.AMBIGUOUS), ((0.0, 0.16), Status.AMBIGUOUS),
                                             ((0.0, 0.14), Status.OK), (None, Status.OK)])
def test_decide_makes_halves_beyond_the_tolerance_ambiguous(offsets, status):
    got, reasons, std = decide([0.05], [(1.0,)], 0.0, None, 0.95, [0.01], TRUST, (1.0,), [1.0], offsets)
    assert got == status and (("halves_disagree" in reasons) == (status == Status.AMBIGUOUS)), reasons
    if offsets is not None and status == Status.AMBIGUOUS:
        assert std[0] >= max(abs(o) for o in offsets)  # the std covers the halves' offsets
