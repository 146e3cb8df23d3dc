"""The VDM initial state message (GiiNav -> VDM estimator), registered into
:data:`shared.messages.MESSAGE_TYPES` by :func:`register`.

Key ``vdmnav/<vehicle>/nav/giinav/init`` (:data:`INIT_SUFFIX`): published once when GiiNav's
hand-over rule holds (``GiiNav.ready_for_vdm``) and answered by a queryable on the same key.
Optional parts are empty rather than absent: ``wind_n`` () or (3,), ``wind_cov`` 0x0 or 3x3,
``omega_b`` () or (3,).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from shared import messages
from shared.messages import Matrix, Message, Vec3, Vec4

INIT_SUFFIX = "nav/giinav/init"


@dataclass(frozen=True)
class VdmInit(Message):
    """GiiNav's state handed to the VDM filter at ``t_ns`` (the last IMU stamp it processed).

    ``lla`` CoM [rad, rad, m], ``v_n`` [m/s] NED, ``q_nb`` scalar-first body FRD -> NED,
    ``bias_f`` [m/s^2], ``bias_w`` [rad/s], ``covariance`` (15, 15) of
    ``[dp_NED m, dv_n, dtheta_b rad, db_f, db_w]``; ``wind_n`` [m/s] and ``wind_cov`` when
    GiiNav estimates wind; ``omega_b`` the last bias-corrected gyro sample [rad/s].
    """

    KIND: ClassVar[str] = "vdm_init"
    lla: Vec3
    v_n: Vec3
    q_nb: Vec4
    bias_f: Vec3
    bias_w: Vec3
    covariance: Matrix = field(compare=False)
    wind_n: tuple[float, ...]
    wind_cov: Matrix = field(compare=False)
    omega_b: tuple[float, ...]


def register() -> None:
    """Add :class:`VdmInit` to ``shared.messages.MESSAGE_TYPES`` (idempotent)."""
    messages.MESSAGE_TYPES.setdefault(VdmInit.KIND, VdmInit)


def empty_matrix() -> Matrix:
    """A 0x0 float64 matrix (an absent optional matrix)."""
    return np.zeros((0, 0), dtype=np.float64)


register()
