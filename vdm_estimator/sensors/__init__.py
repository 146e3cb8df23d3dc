"""Sensor plug-ins, one module per sensor; ``SENSORS`` is the registry (name -> class).

The contract test runs over every entry; :func:`build_sensors` instantiates the enabled ones of
a configuration in fusion order.
"""

from __future__ import annotations

from vdm_estimator.config import PlatformConfig
from vdm_estimator.sensors.airspeed import Airspeed
from vdm_estimator.sensors.baro import Baro
from vdm_estimator.sensors.base import GeneratedSensor
from vdm_estimator.sensors.gnss_pos import GnssPosition
from vdm_estimator.sensors.gnss_vel import GnssVelocity
from vdm_estimator.sensors.imu import Imu
from vdm_estimator.sensors.rpm import Rpm

SENSORS: dict[str, type[GeneratedSensor]] = {
    cls.name: cls for cls in (Imu, GnssPosition, GnssVelocity, Baro, Airspeed, Rpm)
}


def build_sensors(
    cfg: PlatformConfig, only: tuple[str, ...] | None = None
) -> list[GeneratedSensor]:
    """Enabled sensors of ``cfg`` (optionally restricted to ``only``), in registry order."""
    out: list[GeneratedSensor] = []
    for name, cls in SENSORS.items():
        sc = cfg.sensors.get(name)
        if sc is None or not sc.enabled or (only is not None and name not in only):
            continue
        out.append(cls(sc))
    return out


__all__ = ["SENSORS", "GeneratedSensor", "build_sensors"]
