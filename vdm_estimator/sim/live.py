"""A resumable simulator: fly a scenario chunk by chunk and get its sensor messages as it goes.

:class:`LiveSim` sets a flight up exactly as :func:`~vdm_estimator.sim.runner.simulate` does
(same seed streams), flies it with :func:`~vdm_estimator.sim.integrate.run_span` and, for each
:meth:`LiveSim.advance`, returns the messages whose log (arrival) time falls in the advanced span
(a GNSS fix arriving late belongs to the chunk where it arrives). What is precomputed for the
whole flight at construction, so that chunking changes nothing:

- the wind series on the integration grid and the autopilot tick grid (as ``simulate``);
- every random draw of the sensor models (IMU bias processes and noises, GNSS errors and
  latencies, barometer drift, pitot scale, RPM noise, command stamp jitter and latency, the
  clock-sync pairs), in the order :func:`~vdm_estimator.sim.output.messages` draws them.

Truth rows, commands and every sensor message are therefore bit-identical to the one-shot
``messages(simulate(...))`` for any chunking (tested). Memory: about 200 bytes per IMU sample
plus 24 bytes per integration step (30 min at 100 Hz IMU / 500 Hz integration: ~60 MB).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared import keys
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
from vdm_estimator.sim.autopilot import NS_AP, S_HCMD
from vdm_estimator.sim.clocks import time_sync_samples
from vdm_estimator.sim.integrate import run_span
from vdm_estimator.sim.output import SOURCE, Item, t0_ns
from vdm_estimator.sim.runner import Flight, SimSettings, SimulationError, prepare

Arr = np.ndarray
Keyed = tuple[int, int, int, str, Message]  # (log ns, stream rank, index, suffix, message)
# stream ranks: the order of messages() (ties in log time keep it)
R_IMU, R_GNSS, R_BARO, R_AIR, R_RPM, R_CMD, R_SYNC, R_REF = range(8)


@dataclass(frozen=True)
class Draws:
    """All random draws of a flight's sensor streams (the order of ``output.messages``)."""

    imu: sn.ImuErrors
    imu_white: tuple[Arr, Arr, Arr, Arr]  # accel white, accel vib, gyro white, gyro vib (n, 3)
    gnss_err: Arr  # (n_gnss, 3) NED position error [m]
    gnss_vel: Arr  # (n_gnss, 3) velocity noise [m/s]
    gnss_lat_ns: Arr  # (n_gnss,) latency [ns]
    baro: tuple[Arr, float, Arr]  # drift (n,), offset [m], white (n,)
    air: tuple[float, Arr]  # scale factor, white (n,)
    rpm: Arr  # white (n,)
    cmd_jitter: Arr  # (n_cmd,) N(0, 1)
    cmd_lat_ns: Arr  # (n_cmd,) [ns]
    sync: list[Keyed]  # the clock-sync messages (truth independent)


def draw(f: Flight) -> Draws:
    """Draw every sensor random process of flight ``f`` once."""
    seeds = np.random.SeedSequence([f.settings.seed, 7]).spawn(4)
    r_imu, r_gnss, r_air, r_cmd = (np.random.default_rng(s) for s in seeds)
    n = f.n_rows - 1
    err = sn.imu_errors(n, f.dt_store, f.imu_cfg, r_imu)
    white = tuple(r_imu.standard_normal((n, 3)) for _ in range(4))
    g = f.sensors_cfg["gnss"]
    ng = len(range(0, f.n_rows, f.step_of(float(g["rate_hz"]))))
    ge = sn.gauss_markov(ng, np.asarray(g["gm_sigma_ned_m"]), float(g["gm_tau_s"]),
                         1.0 / float(g["rate_hz"]), r_gnss)  # fmt: skip
    ge += r_gnss.standard_normal((ng, 3)) * np.asarray(g["white_sigma_ned_m"])
    gv = r_gnss.standard_normal((ng, 3)) * np.asarray(g["vel_sigma_ned_mps"])
    if "latency_mean_s" in g:
        lat = sn.gnss_latency(ng, float(g["latency_mean_s"]), g.get("latency_max_s"), r_gnss)
    else:
        lat = float(g["latency_base_s"]) + r_gnss.exponential(float(g["latency_exp_mean_s"]), ng)
        spike = r_gnss.uniform(0.0, 1.0, ng) < float(g["latency_spike_prob"])
        lo, hi = g["latency_spike_s"]
        lat[spike] += r_gnss.uniform(float(lo), float(hi), int(spike.sum()))
    cb, ca, cr = (f.sensors_cfg[k] for k in ("baro", "airspeed", "rpm"))
    nb, na, nr = (len(range(0, f.n_rows, f.step_of(float(c["rate_hz"])))) for c in (cb, ca, cr))
    drift = sn.gauss_markov(nb, np.array([cb["drift_sigma_m"]]), float(cb["drift_tau_s"]),
                            1.0 / float(cb["rate_hz"]), r_air)[:, 0]  # fmt: skip
    off = float(cb["offset_sigma_m"]) * r_air.standard_normal()
    baro = (drift, off, r_air.standard_normal(nb))
    air = (1.0 + float(ca["scale_sigma"]) * r_air.standard_normal(), r_air.standard_normal(na))
    rpm = r_air.standard_normal(nr)
    m = int(np.count_nonzero(f.tick))
    jit = r_cmd.standard_normal(m)
    lo, hi = f.sensors_cfg["autopilot_clock"]["cc_latency_s"]
    cl = np.rint(r_cmd.uniform(float(lo), float(hi), m) * 1e9).astype(np.int64)
    ts, tap, arrival = time_sync_samples(f.clock, f.duration_s, f.sensors_cfg["time_sync"], r_cmd)
    t0 = t0_ns()
    pairs = zip(ts.tolist(), tap.tolist(), arrival.tolist(), strict=True)
    sync: list[Keyed] = [
        (t0 + int(round(ar * 1e9)), R_SYNC, j, keys.TIME_SYNC,
         TimeSync(t0 + int(round(t * 1e9)), SOURCE, a))
        for j, (t, a, ar) in enumerate(pairs)
    ]  # fmt: skip
    sync.sort(key=lambda it: it[:3])
    return Draws(err, white, ge, gv, np.rint(lat * 1e9).astype(np.int64), baro, air, rpm,  # type: ignore[arg-type]
                 jit, cl, sync)  # fmt: skip


def _on_grid(r0: int, n: int, step: int) -> Arr:
    """Global row indices in ``[r0, r0 + n)`` that are multiples of ``step``."""
    return np.arange(-(-r0 // step) * step, r0 + n, step)


class LiveSim:
    """A scenario flown on demand: :meth:`advance` flies the next span and returns its messages.

    ``LiveSim("short", SimSettings(seed=3))`` produces, over all its chunks, exactly
    ``messages(simulate("short", SimSettings(seed=3)))`` (and the same truth rows and commands).
    Raises :class:`SimulationError` from :meth:`advance` if the aircraft crashes."""

    def __init__(self, scenario: str, settings: SimSettings | None = None) -> None:
        self.flight = f = prepare(scenario, settings)
        self.draws = draw(f)
        self._x = np.array(f.trim.x, dtype=float)
        self._u = np.array(f.trim.u, dtype=float)
        self._s_ap = np.zeros(NS_AP)
        self._s_ap[S_HCMD] = f.h0
        self._k = 0  # next integration step
        self._row = 0  # next stored row
        self._prev: Arr | None = None  # the last stored row
        self._cum_prop = 0.0  # running sum of the propeller speed (vibration tone phase)
        self._n_cmd = 0
        self._sync_i = 0
        self._pending: list[Keyed] = []
        self._ns = int(round(f.dt_store * 1e9))
        self.chunks = 0
        self._fly(0)  # an empty span: loads the compiled loop now (~40 ms), not in chunk 1

    def _fly(self, k1: int) -> tuple[Arr, Arr, int]:
        """Steps ``self._k .. k1 - 1`` (state carried in place)."""
        f = self.flight
        return run_span(self._x, self._u, f.model.P, f.AP, f.legs, self._s_ap, f.wind, f.tick,
                        f.dt, 1.0 / f.clock.rate_hz, f.store_every, f.ground + 5.0, self._k,
                        k1)  # fmt: skip

    @property
    def t_s(self) -> float:
        """Flight time flown so far [s] (messages logged before it have been returned)."""
        return min(self._k, self.flight.n_steps) * self.flight.dt

    @property
    def duration_s(self) -> float:
        """Flight duration [s]."""
        return self.flight.duration_s

    @property
    def done(self) -> bool:
        """Whether the whole flight has been flown and returned."""
        return self._k > self.flight.n_steps

    def advance(self, seconds: float) -> list[Item]:
        """Fly ``seconds`` [s] more (rounded to IMU samples, at least one; the last chunk ends
        at the flight's duration) and return the messages whose log time falls in the span
        flown, sorted by log time (the last chunk also returns everything arriving after the
        end). Returns [] once :attr:`done`."""
        if not seconds > 0.0:
            raise ValueError(f"LiveSim.advance: seconds must be > 0, got {seconds}")
        if self.done:
            return []
        f = self.flight
        r1 = min(self._row + max(1, round(seconds / f.dt_store)), f.n_rows)
        final = r1 >= f.n_rows
        k1 = f.n_steps + 1 if final else r1 * f.store_every
        store, cmds, status = self._fly(k1)
        if status != 0:
            what = "hit the ground" if status == 1 else "diverged numerically"
            t_fail = store[-1, L.ST_T] if len(store) else self.t_s
            raise SimulationError(f"scenario {f.scenario.name!r} seed {f.settings.seed}: "
                                  f"aircraft {what} at t={t_fail:.1f} s")  # fmt: skip
        new = self._rows_items(store, self._row) + self._cmd_items(cmds)
        self._k, self._row = k1, self._row + len(store)
        self.chunks += 1
        cutoff = t0_ns() + r1 * self._ns
        sync = self.draws.sync
        i = self._sync_i
        while i < len(sync) and (final or sync[i][0] < cutoff):
            i += 1
        cand = self._pending + new + sync[self._sync_i : i]
        self._sync_i = i
        cand.sort(key=lambda it: it[:3])
        n_out = len(cand) if final else next((j for j, it in enumerate(cand) if it[0] >= cutoff),
                                             len(cand))  # fmt: skip
        self._pending = cand[n_out:]
        return [(it[3], it[0], it[4]) for it in cand[:n_out]]

    # ---- messages of new truth rows ------------------------------------------------------
    def _stamps(self, idx: Arr) -> list[int]:
        return (t0_ns() + idx.astype(np.int64) * self._ns).tolist()

    def _rows_items(self, store: Arr, r0: int) -> list[Keyed]:
        out = self._imu(store, r0)
        for fn in (self._gnss, self._air, self._reference):
            out += fn(store, r0)
        self._prev = store[-1].copy()
        return out

    def _imu(self, store: Arr, r0: int) -> list[Keyed]:
        f, d = self.flight, self.draws
        blk = store if self._prev is None else np.vstack((self._prev[None, :], store))
        b0 = r0 if self._prev is None else r0 - 1  # global row of blk[0]
        if len(blk) < 2:
            return []
        fb, wb = sn.imu_truth(blk, f.dt_store)
        e0, e1 = b0, b0 + len(fb)  # error index = sample index - 1
        prop = blk[1:, L.ST_X + L.X_A]
        vib = f.imu_cfg["vibration"]
        scale = (prop / max(f.trim.n, 1.0)) ** 2
        cum = np.cumsum(np.concatenate(([self._cum_prop], prop)))[1:]
        self._cum_prop = float(cum[-1])
        phase = 2.0 * math.pi * vib["blades"] * cum * f.dt_store
        tone = np.stack([np.sin(phase + k) for k in (0.0, 2.1, 4.2)], axis=1)
        err = d.imu
        wf, bf, ww, bw = (a[e0:e1] for a in d.imu_white)
        f_m = (
            fb * (1.0 + err.sf_f) + err.bias_f[e0:e1] + err.sigma_white_f * wf
            + scale[:, None] * (vib["accel_broadband_m_s2"] * bf + vib["accel_tone_m_s2"] * tone)
        )  # fmt: skip
        w_m = (
            wb * (1.0 + err.sf_w) + err.bias_w[e0:e1] + err.sigma_white_w * ww
            + scale[:, None] * vib["gyro_broadband_rad_s"] * bw
        )  # fmt: skip
        ts = self._stamps(np.arange(b0 + 1, b0 + len(blk)))
        dt = f.dt_store
        return [(t, R_IMU, t, keys.IMU, ImuSample(t, SOURCE, tuple(fi), tuple(wi), dt))  # type: ignore[arg-type]
                for t, fi, wi in zip(ts, f_m.tolist(), w_m.tolist(), strict=True)]  # fmt: skip

    def _gnss(self, store: Arr, r0: int) -> list[Keyed]:
        f, d, cfg = self.flight, self.draws, self.flight.sensors_cfg["gnss"]
        step = f.step_of(float(cfg["rate_hz"]))
        idx = _on_grid(r0, len(store), step)
        j = idx // step
        pos, vel = sn.antenna_truth(store[idx - r0], f.model.r_bG)
        lla = sn.ned_offset_to_lla(pos, d.gnss_err[j])
        v = vel + d.gnss_vel[j]
        sp = tuple(float(s) for s in cfg["reported_sigma_ned_m"])
        sv = tuple(float(s) for s in cfg["reported_sigma_vel_mps"])
        out: list[Keyed] = []
        for t, jj, la, p, vv in zip(self._stamps(idx), j.tolist(), d.gnss_lat_ns[j].tolist(),
                                    lla.tolist(), v.tolist(), strict=True):  # fmt: skip
            a = t + la
            out.append((a, R_GNSS, 2 * jj, keys.GNSS_POS, GnssPos(t, SOURCE, tuple(p), sp)))  # type: ignore[arg-type]
            out.append((a + 1000, R_GNSS, 2 * jj + 1, keys.GNSS_VEL,
                        GnssVel(t, SOURCE, tuple(vv), sv)))  # type: ignore[arg-type]  # fmt: skip
        return out

    def _air(self, store: Arr, r0: int) -> list[Keyed]:
        f, d = self.flight, self.draws
        cb, ca, cr = (f.sensors_cfg[k] for k in ("baro", "airspeed", "rpm"))
        out: list[Keyed] = []
        idx = _on_grid(r0, len(store), step := f.step_of(float(cb["rate_hz"])))
        j = idx // step
        drift, off, white = d.baro
        h = store[idx - r0, L.ST_X + 2] + off + drift[j] + cb["white_sigma_m"] * white[j]
        sb = float(cb["reported_sigma_m"])
        out += [(t, R_BARO, t, keys.BARO, Baro(t, SOURCE, v, sb))
                for t, v in zip(self._stamps(idx), h.tolist(), strict=True)]  # fmt: skip
        idx = _on_grid(r0, len(store), step := f.step_of(float(ca["rate_hz"])))
        rows = store[idx - r0]
        w = rows[:, L.ST_X + L.X_W : L.ST_X + L.X_W + 3]
        vx = sn.air_relative_body(rows)[:, 0] + np.cross(w, f.model.r_bP)[:, 0]
        va = vx * d.air[0] + ca["white_sigma_mps"] * d.air[1][idx // step]
        sa = float(ca["reported_sigma_mps"])
        out += [(t, R_AIR, t, keys.AIRSPEED, Airspeed(t, SOURCE, v, sa))
                for t, v in zip(self._stamps(idx), va.tolist(), strict=True)]  # fmt: skip
        idx = _on_grid(r0, len(store), step := f.step_of(float(cr["rate_hz"])))
        rp = 60.0 * store[idx - r0, L.ST_X + L.X_A] + cr["white_sigma_rpm"] * d.rpm[idx // step]
        sr = float(cr["reported_sigma_rpm"])
        out += [(t, R_RPM, t, keys.RPM, Rpm(t, SOURCE, v, sr))
                for t, v in zip(self._stamps(idx), rp.tolist(), strict=True)]  # fmt: skip
        return out

    def _reference(self, store: Arr, r0: int) -> list[Keyed]:
        f = self.flight
        idx = _on_grid(r0, len(store), f.step_of(float(f.sensors_cfg["reference"]["rate_hz"])))
        rows = store[idx - r0]
        x = rows[:, L.ST_X : L.ST_X + L.NX]
        na = f.model.n_actuators
        out: list[Keyed] = []
        for t, r, v, q, w, wn, a in zip(
            self._stamps(idx), x[:, 0:3].tolist(), x[:, L.X_V : L.X_V + 3].tolist(),
            x[:, L.X_Q : L.X_Q + 4].tolist(), x[:, L.X_W : L.X_W + 3].tolist(),
            rows[:, L.ST_WIND : L.ST_WIND + 3].tolist(), x[:, L.X_A : L.X_A + na].tolist(),
            strict=True,
        ):  # fmt: skip
            msg = Reference(t, SOURCE, tuple(r), tuple(v), tuple(q), tuple(w), tuple(wn),  # type: ignore[arg-type]
                            tuple(a))  # fmt: skip
            out.append((t, R_REF, t, keys.REFERENCE_TRUTH, msg))
        return out

    def _cmd_items(self, cmds: Arr) -> list[Keyed]:
        f, d = self.flight, self.draws
        j0, j1 = self._n_cmd, self._n_cmd + len(cmds)
        self._n_cmd = j1
        t_s = cmds[:, 1]
        t_ns = (t0_ns() + np.rint(t_s * 1e9).astype(np.int64)).tolist()
        t_ap = np.rint((f.clock.ap_time_s(t_s) + f.clock.jitter_s * d.cmd_jitter[j0:j1]) * 1e9)
        na = f.model.n_actuators
        out: list[Keyed] = []
        for j, t, ta, la, u in zip(range(j0, j1), t_ns, t_ap.astype(np.int64).tolist(),
                                   d.cmd_lat_ns[j0:j1].tolist(), cmds[:, 2 : 2 + na].tolist(),
                                   strict=True):  # fmt: skip
            uu = tuple(u)
            out.append((t + la, R_CMD, 2 * j, keys.CC_RAW, ControlCommandRaw(0, SOURCE, ta, uu)))
            out.append((t, R_CMD, 2 * j + 1, keys.CC, ControlCommand(t, SOURCE, uu)))
        return out
