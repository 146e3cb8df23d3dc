"""Back-propagation restores the filter's bookkeeping outside x and P (the aiding/rejection
state) and the mean-wind state with its covariance: late GNSS then gives the on-time trajectory
and covariance exactly."""

from __future__ import annotations

import numpy as np

from shared import earth, keys
from vdm_estimator.core.synthetic import SyntheticFlight

from .test_scenarios import S, flight, run_vdm  # noqa: F401  (flight is a fixture)


def test_late_gnss_reproduces_on_time_run_state_and_covariance(
    flight: SyntheticFlight,  # noqa: F811
) -> None:
    # Given the default TP2 tuning (Gauss-Markov gust wind about the mean-wind state) and GNSS
    # delivered 100-300 ms late, shuffled
    rng = np.random.default_rng(2)
    lag = {t: int(rng.uniform(0.1, 0.3) * S) for _, t, _ in flight.messages}

    def late(s: str, t: int) -> int:
        return lag[t] if s in (keys.GNSS_POS, keys.GNSS_VEL) else 0

    # When the on-time and the late run are compared
    a, sa = run_vdm(flight, t_end_s=20.0)
    b, sb = run_vdm(flight, late, t_end_s=20.0, gnss_wait_s=0.05)
    # Then the late one back-propagated, and both end in the same state, mean wind and P
    assert b.n_rollbacks > 50
    common = sorted(set(sa) & set(sb))
    d = max(float(np.linalg.norm(earth.lla_to_ned(sa[k][:3], sb[k][:3]))) for k in common[-500:])
    assert d < 1e-3
    assert a.k == b.k
    wm = a.ekf.platform.layout.sx("wind_mean")  # type: ignore[attr-defined]
    assert np.isfinite(a.ekf.x[wm]).all()
    assert np.allclose(a.ekf.x[wm], b.ekf.x[wm], atol=1e-6)
    assert np.allclose(a.ekf.P, b.ekf.P, rtol=1e-6, atol=1e-12)
