"""Sensor messages and the flight log of a :class:`~vdm_estimator.sim.runner.SimRun`.

Streams (``shared.keys`` suffixes): IMU, GNSS position and velocity (log time = arrival, which
can be out of order), barometer, airspeed, RPM, raw commands in autopilot time (``CC_RAW``,
``t_ns = 0``), the same commands in exact GPS time (``CC``), clock-sync pairs (``TIME_SYNC``) and
the truth (``REFERENCE_TRUTH``). ``FlightInfo.extra`` carries JSON strings: the truth values of
the VDM coefficients at trim, the trim point, lever arms, the drawn clock and IMU errors.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from shared import keys
from shared.flightlog import FlightInfo, FlightLogWriter
from shared.messages import (
    Airspeed,
    Baro,
    ControlCommand,
    ControlCommandRaw,
    GnssPos,
    GnssVel,
    ImuSample,
    Message,
    Reference,
    Rpm,
    TimeSync,
)
from vdm_estimator.sim import layout as L  # noqa: N812
from vdm_estimator.sim import sensors as sn
from vdm_estimator.sim.clocks import stamp_ap_ns, time_sync_samples
from vdm_estimator.sim.config import CONFIG_DIR, load_yaml
from vdm_estimator.sim.runner import SimRun
from vdm_estimator.sim.scenarios import T0_GPS_S
from vdm_estimator.sim.trim import actuator_truth, vdm_truth_coefficients
from vdm_estimator.sim.wind import direction_from_deg

SOURCE = "sim"
Item = tuple[str, int, Message]  # (suffix, log_time_ns, message)


def _cfg(run: SimRun, grp: str) -> dict[str, Any]:
    d = run.sensors_cfg[grp]
    assert isinstance(d, dict)
    return d


def t0_ns() -> int:
    """GPS time [ns] of the simulated flights' start."""
    return T0_GPS_S * 10**9


def _every(run: SimRun, rate: float) -> np.ndarray:
    step = int(round(1.0 / (rate * run.dt_store)))
    return np.arange(0, len(run.store), step)


def _stamp(run: SimRun, idx: np.ndarray) -> list[int]:
    ns = int(round(run.dt_store * 1e9))
    return (t0_ns() + idx.astype(np.int64) * ns).tolist()


def _imu(run: SimRun, rng: np.random.Generator) -> Iterator[Item]:
    f, w, _ = sn.imu_samples(run.store, run.dt_store, run.imu_cfg, run.trim.n, rng)
    ts = _stamp(run, np.arange(1, len(run.store)))
    dt = run.dt_store
    for t, fi, wi in zip(ts, f.tolist(), w.tolist(), strict=True):
        yield keys.IMU, t, ImuSample(t, SOURCE, tuple(fi), tuple(wi), dt)  # type: ignore[arg-type]


def _gnss(run: SimRun, rng: np.random.Generator) -> Iterator[Item]:
    cfg = _cfg(run, "gnss")
    idx = _every(run, float(cfg["rate_hz"]))
    g = sn.gnss_samples(run.store[idx], 1.0 / float(cfg["rate_hz"]), run.model.r_bG, cfg, rng)
    sp = tuple(float(v) for v in cfg["reported_sigma_ned_m"])
    sv = tuple(float(v) for v in cfg["reported_sigma_vel_mps"])
    arr = (np.asarray(_stamp(run, idx)) + np.rint(g["latency"] * 1e9).astype(np.int64)).tolist()
    for t, a, p, v in zip(_stamp(run, idx), arr, g["lla"].tolist(), g["v_n"].tolist(), strict=True):
        yield keys.GNSS_POS, a, GnssPos(t, SOURCE, tuple(p), sp)  # type: ignore[arg-type]
        yield keys.GNSS_VEL, a + 1000, GnssVel(t, SOURCE, tuple(v), sv)  # type: ignore[arg-type]


def _air(run: SimRun, rng: np.random.Generator) -> Iterator[Item]:
    cb, ca, cr = _cfg(run, "baro"), _cfg(run, "airspeed"), _cfg(run, "rpm")
    ib = _every(run, float(cb["rate_hz"]))
    hb = sn.baro_samples(run.store[ib], 1.0 / float(cb["rate_hz"]), cb, rng)
    for t, h in zip(_stamp(run, ib), hb.tolist(), strict=True):
        yield keys.BARO, t, Baro(t, SOURCE, h, float(cb["reported_sigma_m"]))
    ia = _every(run, float(ca["rate_hz"]))
    va = sn.airspeed_samples(run.store[ia], run.model.r_bP, ca, rng)
    for t, v in zip(_stamp(run, ia), va.tolist(), strict=True):
        yield keys.AIRSPEED, t, Airspeed(t, SOURCE, v, float(ca["reported_sigma_mps"]))
    ir = _every(run, float(cr["rate_hz"]))
    rp = sn.rpm_samples(run.store[ir], cr, rng)
    for t, v in zip(_stamp(run, ir), rp.tolist(), strict=True):
        yield keys.RPM, t, Rpm(t, SOURCE, v, float(cr["reported_sigma_rpm"]))


def _commands(run: SimRun, rng: np.random.Generator) -> Iterator[Item]:
    t_s = run.cmds[:, 1]
    t_ns = (t0_ns() + np.rint(t_s * 1e9).astype(np.int64)).tolist()
    t_ap = stamp_ap_ns(run.clock, t_s, rng).tolist()
    lo, hi = _cfg(run, "autopilot_clock")["cc_latency_s"]
    lat = np.rint(rng.uniform(float(lo), float(hi), len(t_s)) * 1e9).astype(np.int64).tolist()
    na = run.model.n_actuators
    for t, ta, la, u in zip(t_ns, t_ap, lat, run.cmds[:, 2 : 2 + na].tolist(), strict=True):
        uu = tuple(u)
        yield keys.CC_RAW, t + la, ControlCommandRaw(0, SOURCE, ta, uu)
        yield keys.CC, t, ControlCommand(t, SOURCE, uu)
    ts, tap, arrival = time_sync_samples(run.clock, run.duration_s, _cfg(run, "time_sync"), rng)
    for t, a, ar in zip(ts.tolist(), tap.tolist(), arrival.tolist(), strict=True):
        tg = t0_ns() + int(round(t * 1e9))
        yield keys.TIME_SYNC, t0_ns() + int(round(ar * 1e9)), TimeSync(tg, SOURCE, a)


def _reference(run: SimRun) -> Iterator[Item]:
    idx = _every(run, float(_cfg(run, "reference")["rate_hz"]))
    rows = run.store[idx]
    x = rows[:, L.ST_X : L.ST_X + L.NX]
    na = run.model.n_actuators
    for t, r, v, q, w, wn, a in zip(
        _stamp(run, idx), x[:, 0:3].tolist(), x[:, L.X_V : L.X_V + 3].tolist(),
        x[:, L.X_Q : L.X_Q + 4].tolist(), x[:, L.X_W : L.X_W + 3].tolist(),
        rows[:, L.ST_WIND : L.ST_WIND + 3].tolist(), x[:, L.X_A : L.X_A + na].tolist(),
        strict=True,
    ):  # fmt: skip
        yield keys.REFERENCE_TRUTH, t, Reference(t, SOURCE, tuple(r), tuple(v), tuple(q),  # type: ignore[arg-type]
                                                 tuple(w), tuple(wn), tuple(a))  # fmt: skip


def _sensor_rngs(run: SimRun) -> list[np.random.Generator]:
    seeds = np.random.SeedSequence([run.settings.seed, 7]).spawn(4)
    return [np.random.default_rng(s) for s in seeds]


def imu_error_summary(run: SimRun) -> dict[str, list[float]]:
    """The flight's IMU error realisation (the same draw as the IMU stream): biases at the start,
    the end and their mean over the flight [m/s^2, rad/s], and scale factors [-]."""
    err = sn.imu_errors(len(run.store) - 1, run.dt_store, run.imu_cfg, _sensor_rngs(run)[0])
    return {
        "bias_f_start": err.bias_f[0].tolist(), "bias_f_end": err.bias_f[-1].tolist(),
        "bias_f_mean": err.bias_f.mean(axis=0).tolist(),
        "bias_w_start": err.bias_w[0].tolist(), "bias_w_end": err.bias_w[-1].tolist(),
        "bias_w_mean": err.bias_w.mean(axis=0).tolist(),
        "sf_f": err.sf_f.tolist(), "sf_w": err.sf_w.tolist(),
    }  # fmt: skip


def messages(run: SimRun) -> list[Item]:
    """All messages of the flight, sorted by log (arrival) time. Deterministic in the seed."""
    r = _sensor_rngs(run)
    items: list[Item] = []
    for gen in (_imu(run, r[0]), _gnss(run, r[1]), _air(run, r[2]), _commands(run, r[3]),
                _reference(run)):  # fmt: skip
        items.extend(gen)
    items.sort(key=lambda it: it[1])
    return items


def apriori_coefficients(platform: str) -> dict[str, float]:
    """The a-priori coefficient values of ``configs/<platform>.yaml`` ({} if it is absent)."""
    path = CONFIG_DIR.parent / f"{platform}.yaml"
    if not path.exists():
        return {}
    coefs = load_yaml(path).get("coefficients", {})
    return {k: float(v["value"]) for k, v in coefs.items() if isinstance(v, dict) and "value" in v}


def coefficient_errors(
    truth: dict[str, float], apriori: dict[str, float]
) -> dict[str, float | None]:
    """Relative difference ``(truth - apriori) / |apriori|`` per VDM coefficient (None where the
    a-priori value is 0 or missing)."""
    return {k: (v - apriori[k]) / abs(apriori[k]) if apriori.get(k) else None
            for k, v in truth.items()}  # fmt: skip


def gnss_latency_summary(run: SimRun) -> dict[str, object]:
    """The GNSS latency model and its realisation in this flight (the draw of the stream):
    mean, max, p95 [s] and the number of fixes arriving before an earlier one."""
    cfg = _cfg(run, "gnss")
    idx = _every(run, float(cfg["rate_hz"]))
    g = sn.gnss_samples(run.store[idx], 1.0 / float(cfg["rate_hz"]), run.model.r_bG, cfg,
                        _sensor_rngs(run)[1])  # fmt: skip
    lat = g["latency"]
    arrival = idx * run.dt_store + lat
    if "latency_mean_s" in cfg:
        model: dict[str, object] = {"kind": "beta", "mean_s": cfg["latency_mean_s"],
                                    "max_s": cfg["latency_max_s"]}  # fmt: skip
    else:
        model = {"kind": "base+exp+spikes", **{k: cfg[k] for k in cfg if k.startswith("latency")}}
    late = arrival[1:] < np.maximum.accumulate(arrival)[:-1]
    return {"model": model, "mean_s": float(lat.mean()), "max_s": float(lat.max()),
            "p95_s": float(np.percentile(lat, 95)), "out_of_order": int(np.sum(late))}  # fmt: skip


def flight_info(run: SimRun) -> FlightInfo:
    """The flight's :class:`FlightInfo` (outages clipped to the flown duration)."""
    m, tr = run.model, run.trim
    outages = tuple((s, min(d, run.duration_s - s)) for s, d in run.scenario.outages
                    if s < run.duration_s)  # fmt: skip
    coefs = vdm_truth_coefficients(m, tr)
    apriori = apriori_coefficients(m.platform)
    extra = {
        "simulator": "vdm_estimator.sim",
        "apriori_config": f"configs/{m.platform}.yaml",
        "truth_config": m.source,
        "vdm_truth_coefficients": json.dumps(coefs, sort_keys=True),
        "truth_parameters": json.dumps({n: float(v) for n, v in zip(L.P_NAMES, m.P, strict=True)}),
        "actuators_truth": json.dumps(actuator_truth(m, tr)),
        "perturbation_fraction": repr(m.fraction),
        "trim": json.dumps(
            {
                "airspeed": tr.airspeed,
                "alpha": tr.alpha,
                "beta": tr.beta,
                "theta": tr.theta,
                "phi": tr.phi,
                "n": tr.n,
                "u": [float(v) for v in tr.u[: m.n_actuators]],
            }
        ),  # fmt: skip
        "lever_arms": json.dumps(
            {"r_bI": m.r_bI.tolist(), "r_bG": m.r_bG.tolist(), "r_bP": m.r_bP.tolist()}
        ),  # fmt: skip
        "imu_model": str(run.imu_cfg["name"]),
        "imu_errors_truth": json.dumps(imu_error_summary(run)),
        "imu_rate_hz": repr(1.0 / run.dt_store),
        "sim_rate_hz": repr(1.0 / run.dt),
        "ap_clock": json.dumps(
            {
                "offset_s": run.clock.offset_s,
                "drift_ppm": run.clock.drift * 1e6,
                "rate_hz": run.clock.rate_hz,
                "jitter_s": run.clock.jitter_s,
            }
        ),
        "wind": json.dumps(
            {
                "mean_n": list(run.scenario.wind.mean_n),
                "variation": run.scenario.wind.variation,
                "turbulence": run.scenario.wind.turbulence,
            }
        ),  # fmt: skip
        "wind_speed_mps": repr(float(np.hypot(*run.scenario.wind.mean_n[:2]))),
        "wind_dir_from_deg": repr(direction_from_deg(run.scenario.wind)),
        "gnss_latency": json.dumps(gnss_latency_summary(run)),
        "sim_settings": json.dumps(run.settings.as_dict()),
        "apriori_coefficients": json.dumps(apriori, sort_keys=True),
        "vdm_coefficient_errors": json.dumps(coefficient_errors(coefs, apriori), sort_keys=True),
        "description": run.scenario.description,
    }
    return FlightInfo(run.scenario.name, m.platform, t0_ns(), run.duration_s, outages,
                      run.settings.seed, extra)  # fmt: skip


def write_flight(run: SimRun, path: str | Path, info: FlightInfo | None = None) -> int:
    """Write the flight log of ``run`` to ``path`` (metadata ``info``, default
    :func:`flight_info`); returns the number of messages."""
    items = messages(run)
    with FlightLogWriter(path, flight_info(run) if info is None else info) as w:
        for suffix, log_ns, msg in items:
            w.write(suffix, msg, log_ns)
    return len(items)
