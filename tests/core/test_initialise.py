import numpy as np
import pytest

from shared.rotations import quat_to_dcm
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.initialise import initial_state
from vdm_estimator.platforms import load_platform

from .conventional import Nav


@pytest.mark.parametrize("reduced", [False, True])
def test_initial_state_blocks(reduced: bool) -> None:
    cfg = load_platform_config("tp2")
    pl = load_platform(cfg, reduced)
    L, nav = pl.layout, Nav()
    u = np.array([0.6, 0.1, -0.2, 0.0])
    x, P = initial_state(pl, nav, u, omega_b=np.array([0.1, 0.0, 0.0]), tas=22.0)
    assert np.array_equal(x[L.sx("pos")], nav.lla)
    assert np.allclose(x[L.sx("omega")], [0.1 - 1e-4, 0.0, 1e-4])
    # actuators in equilibrium with the commands (eq. (5))
    a = cfg.actuators
    assert np.allclose(
        x[L.sx("act")], [ai.gain * ui + ai.offset for ai, ui in zip(a, u, strict=True)]
    )
    # wind = v_n - R_nb [TAS, 0, 0]
    w = nav.v_n - quat_to_dcm(nav.q_nb) @ np.array([22.0, 0.0, 0.0])
    assert np.allclose(x[L.sx("wind")], w)
    # the conventional covariance (with cross terms) is carried over
    assert np.allclose(P[L.sdx("pos"), L.sdx("att")], nav.covariance[0:3, 6:9])
    assert np.allclose(P[L.sdx("vel"), L.sdx("bias_w")], nav.covariance[3:6, 12:15])
    if not reduced:
        sig = {c.name: c.sigma for c in cfg.coefficients}
        c0 = pl.model.coef_names[0]
        assert P[L.sdx("coef"), L.sdx("coef")][0, 0] == pytest.approx(sig[c0] ** 2)
    assert np.all(np.linalg.eigvalsh(P) > 0)


def test_initial_state_without_airspeed_has_zero_wind_large_sigma() -> None:
    cfg = load_platform_config("tp2")
    pl = load_platform(cfg)
    x, P = initial_state(pl, Nav(), np.array([0.5, 0, 0, 0]))
    s = pl.layout.sdx("wind")
    assert np.all(x[pl.layout.sx("wind")] == 0.0)
    # the mean wind takes the initial sigma; the horizontal wind adds the gust's (independent)
    w2, g2 = cfg.filter.init_wind_sigma**2, cfg.tuning.wind.horizontal_sigma**2
    assert np.allclose(np.diag(P[s, s]), [w2 + g2, w2 + g2, w2])
    m = pl.layout.sdx("wind_mean")
    assert np.allclose(P[m, m], w2 * np.eye(2))
    assert np.allclose(P[s.start : s.start + 2, m], w2 * np.eye(2))
    assert np.all(x[pl.layout.sx("wind_mean")] == 0.0)
    with pytest.raises(ValueError, match="command has shape"):
        initial_state(pl, Nav(), np.zeros(3))
