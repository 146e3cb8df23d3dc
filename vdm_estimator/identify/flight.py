"""Flight log -> :class:`FlightInputs` (IMU, navigation source, commands, GNSS fix times).

The navigation source is the conventional INS/GNSS solution computed by GiiNav over the log,
as on any real flight; the log's reference trajectory (``REFERENCE_TRUTH``, simulator logs) only
when asked for (``reference``): a real user's log never has one (issue 14).
Times are seconds after the flight's ``t0_ns`` (GPS time).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from shared import keys
from shared.flightlog import read_flight
from shared.progress import ProgressFactory
from vdm_estimator.config import PlatformConfig
from vdm_estimator.identify.ins import giinav_track
from vdm_estimator.identify.preprocess import NAV_SOURCES, FlightInputs, IdentificationError


def _sec(t_ns: np.ndarray, t0_ns: int) -> np.ndarray:
    return np.asarray((np.asarray(t_ns, dtype=np.int64) - t0_ns) * 1e-9, dtype=np.float64)


def load_flight(
    path: str | Path,
    nav_source: str = "giinav",
    cfg: PlatformConfig | None = None,
    progress: ProgressFactory | None = None,
) -> FlightInputs:
    """Read the streams identification needs; clear error naming the file and what is missing.

    ``nav_source``: ``giinav`` (run the conventional INS/GNSS filter over the log; needs
    ``cfg`` for the lever arms; the IMU biases it estimates are removed from the IMU data), or
    ``reference`` (the log's reference trajectory, simulator logs). ``progress``: the progress
    report of the GiiNav pass."""
    if nav_source not in NAV_SOURCES:
        raise IdentificationError(
            f"{path}: unknown navigation source {nav_source!r} (one of {', '.join(NAV_SOURCES)})"
        )
    try:
        log = read_flight(path)
    except (OSError, ValueError) as exc:
        raise IdentificationError(f"{path}: cannot read flight log: {exc}") from exc
    t0 = log.info.t0_ns
    have = set(log.suffixes())
    if keys.IMU not in have or log.count(keys.IMU) == 0:
        raise IdentificationError(f"{path}: no IMU stream ({keys.IMU})")
    if keys.GNSS_VEL not in have and keys.GNSS_POS not in have:
        raise IdentificationError(
            f"{path}: no GNSS ({keys.GNSS_POS} / {keys.GNSS_VEL}); "
            "identification needs a flight with GNSS"
        )
    if keys.CC not in have or log.count(keys.CC) == 0:
        raise IdentificationError(f"{path}: no control commands in GPS time ({keys.CC})")
    imu = log.arrays(keys.IMU)
    cc = log.arrays(keys.CC)
    gnss_key = keys.GNSS_VEL if keys.GNSS_VEL in have else keys.GNSS_POS
    gnss_t = _sec(log.arrays(gnss_key)["t_ns"], t0)
    act_ref = wind_ref = None
    has_ref = keys.REFERENCE_TRUTH in have and log.count(keys.REFERENCE_TRUTH) > 1
    f_imu, w_imu = np.array(imu["f_b"], dtype=float), np.array(imu["omega_b"], dtype=float)
    if nav_source == "reference" and not has_ref:
        raise IdentificationError(
            f"{path}: --nav-source reference: no reference trajectory ({keys.REFERENCE_TRUTH}); "
            "use the default GiiNav source"
        )
    if nav_source == "giinav":
        if cfg is None:
            raise IdentificationError(f"{path}: the GiiNav source needs the platform config")
        tr = giinav_track(log, cfg, progress=progress)
        if tr.t_ns.size < 2:
            raise IdentificationError(f"{path}: GiiNav did not align (no usable INS/GNSS solution)")
        nav_t, v_n, q, source = _sec(tr.t_ns, t0), tr.v_n, tr.q_nb, "giinav"
        t_imu = _sec(imu["t_ns"], t0)
        for k in range(3):  # remove the estimated biases (interpolated onto the IMU times)
            f_imu[:, k] -= np.interp(t_imu, nav_t, tr.bias_f[:, k])
            w_imu[:, k] -= np.interp(t_imu, nav_t, tr.bias_w[:, k])
    else:
        ref = log.arrays(keys.REFERENCE_TRUTH)
        nav_t, v_n, q = _sec(ref["t_ns"], t0), ref["v_n"], ref["q_nb"]
        act_ref, wind_ref, source = np.asarray(ref["actuators"], float), ref["wind_n"], "reference"
    truth = {}
    raw = log.info.extra.get("vdm_truth_coefficients")
    if raw:
        truth = {str(k): float(v) for k, v in json.loads(raw).items()}
    tas_t = tas = None
    tas_sigma = 0.5 if cfg is None else float(cfg.sensors["airspeed"].noise["sigma_mps"][0])
    pitot = cfg is None or cfg.sensors["airspeed"].enabled  # disabled in the config: unused
    if pitot and keys.AIRSPEED in have and log.count(keys.AIRSPEED) > 1:
        air = log.arrays(keys.AIRSPEED)
        tas_t, tas = _sec(air["t_ns"], t0), np.asarray(air["tas_mps"], float)
        given = np.asarray(air["sigma_mps"], float)
        given = given[given > 0.0]  # 0: the receiver gave none (docs/log-format.md)
        if given.size:
            tas_sigma = float(np.median(given))
    dt = np.asarray(imu["dt_s"], float)
    gnss_h = log.arrays(keys.GNSS_POS)["lla"][:, 2] if keys.GNSS_POS in have else np.zeros(0)
    return FlightInputs(
        t_imu=_sec(imu["t_ns"], t0), f_imu=f_imu, w_imu=w_imu, nav_t=nav_t,
        v_n=np.asarray(v_n, float), q_nb=np.asarray(q, float), cmd_t=_sec(cc["t_ns"], t0),
        u=np.asarray(cc["u"], float),
        gnss_t=gnss_t, imu_dt=float(np.median(dt)) if dt.size else 0.0, act_ref=act_ref,
        wind_ref=None if wind_ref is None else np.asarray(wind_ref, float), nav_source=source,
        truth=truth, label=str(path), tas_t=tas_t, tas=tas, tas_sigma=tas_sigma,
        has_reference=has_ref, h_mean=float(np.mean(gnss_h)) if gnss_h.size else math.nan,
    )  # fmt: skip
