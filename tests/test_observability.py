import numpy as np

from shoreviz.cameras import ATTITUDE, FrameCamera, pixels_at
from shoreviz.geo.projection import densify
from shoreviz.matcher.observability import describe, observability

CAM = FrameCamera(3000, 2000, 2500.0, 2500.0)
ANG = (30.0, 1.0, -2.0)


def _run(lines, noise=0.4, seed=0):
    pts = densify(lines, 0.05)
    u, v = pixels_at(CAM, ATTITUDE, pts.enu_m, ANG)
    ok = np.isfinite(u) & (u >= 0) & (u < CAM.width_px) & (v >= 0) & (v < CAM.height_px)
    d = np.abs(np.random.default_rng(seed).normal(0, noise, len(u))).astype(np.float32)
    d[~ok] = np.nan
    return observability(pts.enu_m, pts.line_id, CAM, ANG, ok, d, grid_step_deg=0.0)


def test_straight_line_is_weak_and_named():
    line = np.array([[-80.0, -5.0, -100.0], [80.0, 5.0, -100.0]])
    obs = _run([line])
    assert obs.weak
    assert obs.eigen_ratio < 1e-4
    # the undetermined combination slides the line along itself
    w = obs.eigenvectors[:, 0]
    assert np.isfinite(obs.std_deg).all()
    assert obs.std_deg.max() > 0.05
    assert "pitch" in obs.weakest_words or "roll" in obs.weakest_words
    assert abs(w[0]) < 0.5


def test_corner_is_observable_with_small_std():
    quay = np.array([[-60.0, -20.0, -100.0], [10.0, -20.0, -100.0], [10.0, 40.0, -100.0], [50.0, 45.0, -100.0]])
    obs = _run([quay])
    assert not obs.weak
    assert obs.eigen_ratio > 1e-2
    assert (obs.std_deg < 0.01).all()
    d = obs.as_dict()
    assert set(obs.std_dict()) == {"yaw_deg", "pitch_deg", "roll_deg"}
    assert d["weak"] is False and len(d["eigenvalues"]) == 3


def test_std_grows_with_residual_noise():
    quay = np.array([[-60.0, -20.0, -100.0], [10.0, -20.0, -100.0], [10.0, 40.0, -100.0]])
    a, b = _run([quay], noise=0.4), _run([quay], noise=1.6)
    assert np.all(b.std_deg > 2 * a.std_deg)


def test_too_few_points():
    line = np.array([[0.0, 0.0, -100.0], [0.2, 0.0, -100.0]])
    assert _run([line]) is None


def test_describe():
    assert describe(np.array([0.0, 0.7, 0.7])).endswith("(pitch and roll together)")
    assert describe(np.array([-1.0, 0.01, 0.0])) == "+1.00 yaw (mostly yaw)"


def test_covariance_is_the_std_squared_and_maps_to_other_axes():
    """The linearised covariance's diagonal is the std squared (grid quantisation and the
    systematic floor included), and it is symmetric positive definite: the std of other
    quantities (azimuth/tilt/swing, shoreviz/matcher/trust.py mapped_std) is read from it."""
    quay = np.array([[-60.0, -20.0, -100.0], [10.0, -20.0, -100.0], [10.0, 40.0, -100.0], [50.0, 45.0, -100.0]])
    pts = densify([quay], 0.05)
    u, v = pixels_at(CAM, ATTITUDE, pts.enu_m, ANG)
    ok = np.isfinite(u)
    d = np.abs(np.random.default_rng(1).normal(0, 0.5, len(u))).astype(np.float32)
    obs = observability(pts.enu_m, pts.line_id, CAM, ANG, ok, d, grid_step_deg=0.01)
    cov = obs.covariance
    assert cov is not None and cov.shape == (3, 3)
    assert np.allclose(np.sqrt(np.diag(cov)), obs.std, rtol=1e-9)
    assert np.allclose(cov, cov.T)
    assert np.linalg.eigvalsh(cov).min() > 0
    # a straight line leaves one combination undetermined only in the limit: still finite here,
    # and its covariance is dominated by that combination (the weakest eigenvector)
    line = np.array([[-80.0, -5.0, -100.0], [80.0, 5.0, -100.0]])
    weak = _run([line])
    w, vec = np.linalg.eigh(weak.covariance)
    assert abs(float(vec[:, -1] @ weak.eigenvectors[:, 0])) > 0.99
