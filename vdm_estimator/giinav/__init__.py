"""GiiNav: conventional INS/GNSS navigation, in-air alignment and the comparison baselines.

Modules: ``strapdown`` (NED/WGS84 mechanisation, public API over the numba ``_kernels``),
``ekf`` (15/18-state error-state EKF, Joseph update, chi-square gate, delayed fusion),
``measurements`` (GNSS position/velocity with lever arm, airspeed + zero sideslip; numba copies
in ``_meas_kernels``), ``align`` (tilt AHRS + Gaussian-sum yaw filter), ``navigator``
(:class:`GiiNav`), ``baselines`` (inertial coasting, wind dead reckoning, event replay),
``testing`` (truth-trajectory and sensor generator), ``bench`` (throughput benchmark).

Frames/units follow ``docs/conventions.md``: ``t_ns`` int GPS ns, ``lla`` [rad, rad, m],
``v_n`` NED [m/s], ``q_nb`` scalar-first Hamilton, body-frame attitude error, position error in
NED metres.
"""

from vdm_estimator.giinav.baselines import (
    SensorEvent,
    ins_coasting,
    run_events,
    wind_dead_reckoning,
)
from vdm_estimator.giinav.config import GiiNavConfig, ImuNoise
from vdm_estimator.giinav.navigator import GiiNav, GiiNavSolution, VdmInitialState

__all__ = [
    "GiiNav",
    "GiiNavConfig",
    "GiiNavSolution",
    "ImuNoise",
    "SensorEvent",
    "VdmInitialState",
    "ins_coasting",
    "run_events",
    "wind_dead_reckoning",
]
