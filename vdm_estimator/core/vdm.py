"""Assembly of the VDM filter: platform, sensors, initial state, resource manager, reduction.

This is what the estimator service and the offline runner both call (same code path).
"""

from __future__ import annotations

import numpy as np

from vdm_estimator.config import PlatformConfig
from vdm_estimator.core.ekf import EKF
from vdm_estimator.core.health import HealthMonitor
from vdm_estimator.core.initialise import ConventionalState, initial_state
from vdm_estimator.core.manager import (
    Converter,
    Recovery,
    ResourceManager,
    StreamSpec,
    SwitchFactory,
)
from vdm_estimator.core.model import Arr, PlatformModel
from vdm_estimator.layout import load_model
from vdm_estimator.platforms import load_platform
from vdm_estimator.platforms.base import VdmPlatform
from vdm_estimator.platforms.reduction import reduce_platform
from vdm_estimator.sensors import build_sensors

#: Expected command period and waiting time when the configuration does not name them [s].
#: Commands wait 30 ms for late arrivals (time-sync re-tagging delays them by a few ms): a
#: command later than that is back-propagated.
COMMAND_SPEC = StreamSpec(period_s=0.02, wait_s=0.03)


def make_reducer(full: VdmPlatform) -> SwitchFactory:
    """Switch factory ``x -> (reduced platform, converter)`` for ``full`` (the reduced generated
    model is loaded, and its functions compiled, now rather than inside the critical section)."""
    model = load_model(full.name, "reduced")
    warm = type(full)(model, full.cfg, overrides=full.coefficient_estimates(np.zeros(full.n_x)))
    xr = np.zeros(warm.n_x)
    xr[warm.layout.sx("quat")] = [1.0, 0.0, 0.0, 0.0]
    out = np.zeros(warm.n_x)
    warm.retract(xr, np.zeros(warm.n_dx), out)
    warm_up(warm, xr)

    def factory(x: Arr) -> tuple[PlatformModel, Converter]:
        return reduce_platform(full, x, model)

    return factory


def warm_up(platform: VdmPlatform, x: Arr) -> None:
    """Call every generated function of ``platform`` once (numba compiles or loads it now), so
    the first epoch after a switch or a hand-over does not pay for it (it took 67 ms)."""
    u = np.zeros(platform.n_u)
    platform.f(x, u, np.zeros(platform.n_x))
    platform.F(x, u, np.zeros((platform.n_dx, platform.n_dx)))
    platform.G(x, u, np.zeros((platform.n_dx, platform.n_w)))
    m = platform.model
    for name, h in m.h.items():
        dim = m.sensor_dims[name]
        h(x, u, platform.p, np.zeros(dim))
        m.H[name](x, u, platform.p, np.zeros((dim, platform.n_dx)))


def build_vdm(
    cfg: PlatformConfig,
    nav: ConventionalState,
    u0: Arr,
    omega_b: Arr | None = None,
    tas: float | None = None,
    sensors: tuple[str, ...] | None = None,
    reduce_after_s: float | None = None,
    command_spec: StreamSpec = COMMAND_SPEC,
    baro_h: float | None = None,
) -> ResourceManager:
    """A running VDM filter initialised at ``nav.t_ns`` (epoch 0) in the full layout
    (``core/initialise.py``; ``baro_h``, the latest barometric height, aligns the baro offset).

    The switch to the reduced layout is scheduled ``reduce_after_s`` (default: the config's
    ``filter.reduce_after_s``; negative: never) after initialisation.
    """
    full = load_platform(cfg, reduced=False)
    x0, P0 = initial_state(full, nav, u0, omega_b, tas, baro_h)
    warm_up(full, x0)
    f = cfg.filter
    sens = build_sensors(cfg, sensors)
    # the aiding streams and the coasting rule always; the forced re-fusion only if after_s > 0
    # (recovery.after_s 0 used to disable coasting detection with it)
    recovery = Recovery(
        full.tuning.recovery.after_s,
        {"gnss_pos": ("pos",), "gnss_vel": ("vel",)},
        full.tuning.wind.coast_after_s,
    )
    rm = ResourceManager(
        EKF(full, x0, P0),
        [(s, s.spec) for s in sens],
        command_spec,
        t0_ns=nav.t_ns,
        period_s=f.period_s,
        retention_s=f.retention_s,
        capacity=f.buffer_capacity,
        u0=u0,
        recovery=recovery,
        health=HealthMonitor(full.tuning.health, full),
    )
    after = f.reduce_after_s if reduce_after_s is None else reduce_after_s
    if after >= 0:
        rm.schedule_switch(nav.t_ns + round(after * 1e9), make_reducer(full))
    return rm


#: a wind estimate faster than this is not carried over a health reset [m/s]
MAX_CARRIED_WIND = 40.0


#: a baro offset larger than this is not carried over a health reset [m]
MAX_CARRIED_BARO = 1000.0


def _carry(old: ResourceManager, new: ResourceManager, blocks: tuple[str, ...],
           limit: float) -> bool:  # fmt: skip
    """Copy ``blocks`` (value and joint covariance, decorrelated from the rest) from the old
    filter into the new one if they are finite and below ``limit``; whether they were."""
    lo, ln = old.ekf.platform.layout, new.ekf.platform.layout  # type: ignore[attr-defined]
    ix_o, ix_n = (np.r_[tuple(L.sx(b) for b in blocks)] for L in (lo, ln))
    id_o, id_n = (np.r_[tuple(L.sdx(b) for b in blocks)] for L in (lo, ln))
    v, Pv = old.ekf.x[ix_o], old.ekf.P[np.ix_(id_o, id_o)]
    if not (np.isfinite(v).all() and np.isfinite(Pv).all() and np.abs(v).max() < limit):
        return False
    ekf = new.ekf
    ekf.x[ix_n] = v
    ekf.P[id_n, :] = 0.0
    ekf.P[:, id_n] = 0.0
    ekf.P[np.ix_(id_n, id_n)] = Pv
    return True


def reset_vdm(
    old: ResourceManager,
    cfg: PlatformConfig,
    nav: ConventionalState,
    u0: Arr,
    omega_b: Arr | None = None,
    tas: float | None = None,
    sensors: tuple[str, ...] | None = None,
    reduce_after_s: float | None = None,
    baro_h: float | None = None,
) -> ResourceManager:
    """Health reset (``core/health.py``): a new filter initialised in the air from the
    conventional solution ``nav``, as at the hand-over (coefficients back to their priors),
    keeping the old filter's wind and mean wind with their covariance when they are finite and
    plausible (the conventional filter has no air-relative information to give them back), and
    its baro offset (learnt while aided: aligned to a coasting conventional height instead, it
    would lock that height's error in)."""
    rm = build_vdm(cfg, nav, u0, omega_b, tas, sensors, reduce_after_s, baro_h=baro_h)
    carried = _carry(old, rm, ("wind", "wind_mean"), MAX_CARRIED_WIND)
    carried |= _carry(old, rm, ("baro_bias",), MAX_CARRIED_BARO)
    if carried:
        rm.ekf.mark_good()
        rm.history.save(0, rm.ekf.x, rm.ekf.P)
    return rm


def reduce_now(rm: ResourceManager) -> bool:
    """Switch ``rm`` to the reduced layout now (e.g. on a ``cmd/reduce_state`` command).

    Returns False (and does nothing) if it is already reduced. Cancels a scheduled switch.
    """
    pl = rm.ekf.platform
    if pl.reduced or not isinstance(pl, VdmPlatform):
        return False
    factory = make_reducer(pl)  # loads the reduced model outside the critical section
    rm.cancel_switch()
    rm.switch_now(factory)
    return True
