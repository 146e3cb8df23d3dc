"""Back-propagation restores the filter's bookkeeping outside x and P (the platform's tracked
mean wind, the aiding/rejection state): late GNSS then gives the on-time trajectory exactly."""

from __future__ import annotations

import numpy as np

from shared import earth, keys
from vdm_estimator.core.synthetic import SyntheticFlight

from .test_scenarios import S, flight, run_vdm  # noqa: F401  (flight is a fixture)


def test_late_gnss_reproduces_on_time_run_including_tracked_mean_wind(
    flight: SyntheticFlight,  # noqa: F811
) -> None:
    # Given the default TP2 tuning (Gauss-Markov gust wind about a tracked mean, kept outside
    # the state) and GNSS delivered 100-300 ms late, shuffled
    rng = np.random.default_rng(2)
    lag = {t: int(rng.uniform(0.1, 0.3) * S) for _, t, _ in flight.messages}

    def late(s: str, t: int) -> int:
        return lag[t] if s in (keys.GNSS_POS, keys.GNSS_VEL) else 0

    # When the on-time and the late run are compared
    a, sa = run_vdm(flight, t_end_s=20.0)
    b, sb = run_vdm(flight, late, t_end_s=20.0, gnss_wait_s=0.05)
    # Then the late one back-propagated, and both end in the same state and tracked mean wind
    assert b.n_rollbacks > 50
    assert np.isfinite(a.ekf.platform.wind_mean).all()  # type: ignore[attr-defined]
    common = sorted(set(sa) & set(sb))
    d = max(float(np.linalg.norm(earth.lla_to_ned(sa[k][:3], sb[k][:3]))) for k in common[-500:])
    assert d < 1e-3
    wa = a.ekf.platform.wind_mean  # type: ignore[attr-defined]
    wb = b.ekf.platform.wind_mean  # type: ignore[attr-defined]
    assert np.allclose(wa, wb, atol=1e-6)
