"""Sensor plug-in base: a generated observation ``h_<s>``/``H_<s>`` plus message handling.

A sensor is bound to a platform layout (:meth:`GeneratedSensor.bind`, again after a state
reduction) and takes its generated functions from it; subclasses turn a message into
``(z, R)`` (VDMNav Sec. IV-E steps 1-3) and may map the innovation into other units.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from scipy.stats import chi2

from vdm_estimator.config import SensorConfig
from vdm_estimator.core.manager import StreamSpec
from vdm_estimator.core.model import Arr, PlatformModel
from vdm_estimator.platforms.base import GenFn, VdmPlatform
from vdm_estimator.sensor_sigma import sigma_or


def _noop(x: Arr, u: Arr, p: Arr, out: Arr) -> None:
    raise RuntimeError("sensor used before bind()")


class GeneratedSensor:
    """Observation of one stream through the platform's generated code.

    Parameters
    ----------
    cfg
        The sensor's configuration section (noise, period, waiting time, gate probability).
    """

    #: stream / generated-observation name; subclasses set it
    name: ClassVar[str] = ""
    #: measurement size
    dim: ClassVar[int] = 0
    #: message type handled (``shared.messages`` class)
    message: ClassVar[type]
    #: the model depends on the air density (forces), so on the height through the ISA
    uses_density: ClassVar[bool] = False

    def __init__(self, cfg: SensorConfig) -> None:
        if cfg.name != self.name:
            raise ValueError(f"sensor {self.name!r} given the config section of {cfg.name!r}")
        if not 0.5 <= cfg.gate < 1.0:
            raise ValueError(f"sensors.{self.name}.gate must be in [0.5, 1), got {cfg.gate}")
        self.cfg = cfg
        self.gate = float(chi2.ppf(cfg.gate, self.dim))
        self.spec = StreamSpec(cfg.period_s, cfg.wait_s)
        self._h: GenFn = _noop
        self._H: GenFn = _noop
        self._p = np.zeros(0)
        self._zhat = np.zeros(self.dim)

    def noise(self, key: str, n: int) -> Arr:
        """Configured noise ``key`` as an (n,) vector (a scalar is broadcast)."""
        v = np.asarray(self.cfg.noise[key], dtype=np.float64)
        return np.broadcast_to(v, (n,)).copy() if v.size in (1, n) else _bad(self.name, key, n)

    def bind(self, platform: PlatformModel) -> None:
        """Take ``h_<name>``, ``H_<name>`` and ``p`` from ``platform`` (a :class:`VdmPlatform`)."""
        if not isinstance(platform, VdmPlatform):
            raise TypeError(f"sensor {self.name}: cannot bind to {type(platform).__name__}")
        self.platform = platform
        self._h, self._H = platform.observation(self.name)
        self._p = platform.p
        self._zp, self._zm = np.zeros(self.dim), np.zeros(self.dim)

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        """``(z, R)`` of a message; subclasses implement it."""
        raise NotImplementedError

    def observe(self, x: Arr, u: Arr, z: Arr, y_out: Arr, H_out: Arr) -> None:
        """``y = z - h(x, u)`` and ``H`` (m, n_dx) from the generated code; a model of the
        forces (``uses_density``) at the air density of ``x``'s height, with its height
        derivative in the down column (:meth:`VdmPlatform.density_column`)."""
        if self.uses_density:
            self.platform.set_density(x)
        self._h(x, u, self._p, self._zhat)
        self._H(x, u, self._p, H_out)
        if self.uses_density:
            k = self.platform.density_column(self._h, x, u, self._zp, self._zm)
            if k != 0.0:
                H_out[:, self.platform.down_dx] += k * self._zp
        np.subtract(z, self._zhat, out=y_out)

    def check(self, msg: Any) -> None:
        """TypeError naming the sensor if ``msg`` is not its message type."""
        if not isinstance(msg, self.message):
            raise TypeError(
                f"sensor {self.name}: expected {self.message.__name__}, got {type(msg).__name__}"
            )


def _bad(name: str, key: str, n: int) -> Arr:
    raise ValueError(f"sensors.{name}.{key}: expected 1 or {n} values")


def diag_or(config_sigma: Arr, msg_sigma: tuple[float, ...] | float) -> Arr:
    """Covariance diag from the message's 1-sigma where positive, else the configured one
    (the rule of :mod:`vdm_estimator.sensor_sigma`)."""
    s = sigma_or(msg_sigma, config_sigma)
    return np.diag(s * s)
