"""Error-state EKF over a :class:`~vdm_estimator.core.model.PlatformModel` (VDMNav Sec. II, IV).

Prediction: the nominal state is integrated with classic RK4 over one filter period with the
command held constant (zero-order hold); the error-state covariance is propagated with
``Phi = I + F dt + F^2 dt^2 / 2`` (F at the start of the step) and ``Qd = G Qc G^T dt``
(``docs/estimator.md``). Update: innovation from the sensor model, chi-square gate on the
normalised innovation squared, gain, Joseph-form covariance update, symmetrisation, retraction of
the correction onto the nominal state and quaternion renormalisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vdm_estimator.core.kernels import (
    covariance_predict,
    joseph_update,
    normalise_quat,
    rk4_combine,
    rk4_stage,
    save_if_finite,
)
from vdm_estimator.core.model import Arr, PlatformModel, SensorModel, check_sizes

#: aiding streams: they may correct the heading whatever ``heading_from_model`` says
AIDING_SENSORS = frozenset(("gnss_pos", "gnss_vel"))

#: measurement rows of a stream that come through the vehicle model (the rest measure a state
#: directly): the IMU's accelerometer rows, not its gyro rows, which measure the body rate and
#: legitimately correct the attitude the model's rate integrated; other streams: all rows
MODEL_ROWS = {"imu": 3}

#: largest innovation magnitude the recovery inflation uses (units of the sensor, m or m/s)
MAX_INFLATE = 1.0e6


@dataclass(frozen=True)
class UpdateResult:
    """Outcome of one update: accepted by the gate, and the normalised innovation squared."""

    accepted: bool
    nis: float


class EKF:
    """The filter: nominal state ``x`` (n_x,), error covariance ``P`` (n_dx, n_dx).

    All work arrays are preallocated for the platform's sizes; :meth:`set_platform` re-sizes them
    (state reduction).
    """

    def __init__(self, platform: PlatformModel, x0: Arr, P0: Arr) -> None:
        self.set_platform(platform, x0, P0)

    def set_platform(self, platform: PlatformModel, x0: Arr, P0: Arr) -> None:
        """Use ``platform`` from now on, starting from ``x0``, ``P0`` (copied)."""
        check_sizes(platform, x0, P0, "EKF")
        self.platform = platform
        n_x, n_dx, n_w = platform.n_x, platform.n_dx, platform.n_w
        self.x = np.array(x0, dtype=np.float64)
        self.P = np.array(P0, dtype=np.float64)
        self._k = np.zeros((4, n_x))
        self._xt = np.zeros(n_x)
        self._F = np.zeros((n_dx, n_dx))
        self._G = np.zeros((n_dx, n_w))
        self._I = np.eye(n_dx)
        self._dx = np.zeros(n_dx)
        self._x_new = np.zeros(n_x)
        self._q0 = -1 if platform.quat is None else int(platform.quat.start)
        self._constrain = getattr(platform, "constrain", None)  # optional platform hook
        self._qc_coast = getattr(platform, "qc_coast", platform.qc)  # Qc while coasting
        # gain mask while coasting (0: consider element, Schmidt update) and the platform's
        # coasting hook (coefficients held); a toy platform may have neither
        self._mask_aided = np.ones(n_dx)
        self._mask_coast = np.asarray(getattr(platform, "coast_gain_mask", self._mask_aided))
        self._hold = getattr(platform, "hold_coefficients", None)
        # the platform's ``model_heading`` policy: whether model-based observations (all but
        # GNSS; of the IMU its accelerometer rows) may turn the heading "always", only while
        # aided ("aided") or "never"; where not, their gain's heading direction is projected
        # out (a consider direction, Joseph-exact P)
        self._att0 = -1 if platform.quat is None else int(getattr(platform, "att_dx_start", -1))
        self._heading_policy = str(getattr(platform, "model_heading", "always"))
        self._proj = np.eye(3)
        self._x_good = self.x.copy()
        self._P_good = self.P.copy()
        if not hasattr(self, "coasting"):
            self.coasting = False  # set by the resource manager: no aiding accepted recently
        if not hasattr(self, "n_resets"):
            self.n_resets = 0  # non-finite state: restored from the last good prior (counted)

    def _normalise_quat(self, x: Arr) -> None:
        if self._q0 >= 0:
            normalise_quat(x, self._q0)

    def predict(self, u: Arr, dt: float) -> None:
        """Propagate ``x``, ``P`` over ``dt`` [s] with command ``u`` held (VDMNav eq. (1)-(6))."""
        pl, x, k, xt = self.platform, self.x, self._k, self._xt
        u = pl.model_commands(u)
        if self._hold is not None:
            self._hold(self.coasting)
        # covariance Jacobians at the start of the step
        pl.F(x, u, self._F)
        pl.G(x, u, self._G)
        # RK4 of the nominal state
        pl.f(x, u, k[0])
        rk4_stage(x, k[0], 0.5 * dt, xt)
        pl.f(xt, u, k[1])
        rk4_stage(x, k[1], 0.5 * dt, xt)
        pl.f(xt, u, k[2])
        rk4_stage(x, k[2], dt, xt)
        pl.f(xt, u, k[3])
        rk4_combine(x, k, dt, self._q0)
        qc = self._qc_coast if self.coasting else pl.qc
        covariance_predict(self.P, self._F, self._G, qc, dt)
        self._guard()

    def mark_good(self) -> None:
        """Take the current ``(x, P)`` as the guard's last finite state (after a rollback)."""
        self._x_good[:] = self.x
        self._P_good[:] = self.P

    def _guard(self) -> None:
        """Numerical guard: a non-finite state or covariance diagonal is replaced by the last
        finite one (its covariance diagonal doubled, as it is older than this epoch); counted in
        ``n_resets``. Never raises."""
        if save_if_finite(self.x, self.P, self._x_good, self._P_good):
            return
        self.n_resets += 1
        self.x[:] = self._x_good
        self.P[:] = self._P_good
        self.P[np.diag_indices_from(self.P)] *= 2.0

    def update(
        self, sensor: SensorModel, z: Arr, R: Arr, u: Arr, y: Arr, H: Arr, force: bool = False
    ) -> UpdateResult:
        """Fuse measurement ``z`` with noise ``R`` (m, m) of ``sensor`` (command ``u`` in force).

        ``y`` (m,) and ``H`` (m, n_dx) are caller-owned work arrays. The update is skipped when
        the normalised innovation squared exceeds ``sensor.gate`` (unless ``force``).
        """
        sensor.observe(self.x, self.platform.model_commands(u), z, y, H)
        mask = self._mask_coast if self.coasting else self._mask_aided
        pol = self._heading_policy
        model_based = sensor.name not in AIDING_SENSORS
        p0 = (
            self._att0
            if model_based and (pol == "never" or (pol == "aided" and self.coasting))
            else -1
        )
        if p0 >= 0:
            self._heading_projector()
        rows = MODEL_ROWS.get(sensor.name, int(R.shape[0]))
        ok, nis = joseph_update(
            self.P, H, R, y, float(sensor.gate), force, self._dx, mask, p0, self._proj, rows
        )
        if not ok:
            return UpdateResult(False, nis)
        self.platform.retract(self.x, self._dx, self._x_new)
        self.x, self._x_new = self._x_new, self.x
        self._normalise_quat(self.x)
        if self._constrain is not None:
            self._constrain(self.x)
        self._guard()
        return UpdateResult(True, nis)

    def _heading_projector(self) -> None:
        """``proj = I - r r^T`` with ``r`` the local down axis in body axes (third row of the
        body-to-NED rotation): a body-frame attitude correction ``M dtheta`` has no component
        about the vertical, i.e. leaves the heading alone (``docs/estimator.md``, round 6)."""
        q0 = self._q0
        a, b, c, d = self.x[q0], self.x[q0 + 1], self.x[q0 + 2], self.x[q0 + 3]
        r = np.array([2.0 * (b * d - a * c), 2.0 * (c * d + a * b), a * a - b * b - c * c + d * d])
        r /= np.linalg.norm(r)
        np.subtract(np.eye(3), np.outer(r, r), out=self._proj)

    def inflate_for(self, idx: Arr, y: Arr) -> None:
        """Recovery (``docs/estimator.md``): decorrelate the error-state elements ``idx`` from
        the rest and add ``max |y|^2`` to their variances, so that the next forced update of the
        sensor observing them moves them (close) to its measurement; ``y`` is its innovation.
        A non-finite or absurd innovation (beyond ``MAX_INFLATE``, the state has diverged) inflates
        by ``MAX_INFLATE`` only; the non-finite guard handles the rest."""
        ii = np.asarray(idx, dtype=np.int64)
        m = float(np.max(np.abs(y))) if len(y) else 0.0
        m = m if math.isfinite(m) and m < MAX_INFLATE else MAX_INFLATE
        keep = np.diag(self.P)[ii].copy()
        self.P[ii, :] = 0.0
        self.P[:, ii] = 0.0
        self.P[ii, ii] = keep + m * m
