"""Flight log -> :class:`FlightInputs` (IMU, navigation source, commands, GNSS fix times).

The navigation source is the log's reference trajectory (``REFERENCE_TRUTH``) when present;
otherwise the conventional INS/GNSS solution (``NAV_GIINAV`` stream) when the log carries one.
Times are seconds after the flight's ``t0_ns`` (GPS time).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from shared import keys
from shared.flightlog import read_flight
from vdm_estimator.identify.preprocess import FlightInputs, IdentificationError


def _sec(t_ns: np.ndarray, t0_ns: int) -> np.ndarray:
    return np.asarray((np.asarray(t_ns, dtype=np.int64) - t0_ns) * 1e-9, dtype=np.float64)


def load_flight(path: str | Path) -> FlightInputs:
    """Read the streams identification needs; clear error naming the file and what is missing."""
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
    if keys.REFERENCE_TRUTH in have and log.count(keys.REFERENCE_TRUTH) > 1:
        ref = log.arrays(keys.REFERENCE_TRUTH)
        nav_t, v_n, q = _sec(ref["t_ns"], t0), ref["v_n"], ref["q_nb"]
        act_ref, wind_ref, source = np.asarray(ref["actuators"], float), ref["wind_n"], "reference"
    elif keys.NAV_GIINAV in have and log.count(keys.NAV_GIINAV) > 1:
        nav = log.arrays(keys.NAV_GIINAV)
        nav_t, v_n, q, source = _sec(nav["t_ns"], t0), nav["v_n"], nav["q_nb"], "giinav"
    else:
        raise IdentificationError(
            f"{path}: no navigation solution: needs a reference ({keys.REFERENCE_TRUTH}) or an "
            f"INS/GNSS solution ({keys.NAV_GIINAV}); run GiiNav over the flight first"
        )
    truth = {}
    raw = log.info.extra.get("vdm_truth_coefficients")
    if raw:
        truth = {str(k): float(v) for k, v in json.loads(raw).items()}
    dt = np.asarray(imu["dt_s"], float)
    return FlightInputs(
        t_imu=_sec(imu["t_ns"], t0), f_imu=np.asarray(imu["f_b"], float),
        w_imu=np.asarray(imu["omega_b"], float), nav_t=nav_t, v_n=np.asarray(v_n, float),
        q_nb=np.asarray(q, float), cmd_t=_sec(cc["t_ns"], t0), u=np.asarray(cc["u"], float),
        gnss_t=gnss_t, imu_dt=float(np.median(dt)) if dt.size else 0.0, act_ref=act_ref,
        wind_ref=None if wind_ref is None else np.asarray(wind_ref, float), nav_source=source,
        truth=truth, label=str(path),
    )  # fmt: skip
