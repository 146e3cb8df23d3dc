"""Offline runner: ``vdmnav navigate FLIGHT --config CONFIG --outage START:DURATION -o SOLUTION``.

Replays a recorded flight in arrival order through the same code the services run: GiiNav (the
conventional INS/GNSS filter) from the start, the VDM filter from GiiNav's in-air hand-over on.
GNSS is withheld from both during the outages. The solution file is described in
``docs/solution-format.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from shared import keys
from shared.messages import (
    Airspeed,
    Baro,
    ControlCommand,
    GnssPos,
    GnssVel,
    ImuSample,
    Message,
)
from shared.progress import ProgressFn, add_quiet_argument
from vdm_estimator.config import PlatformConfig, load_platform_config
from vdm_estimator.config_model import check_model
from vdm_estimator.core.manager import ResourceManager
from vdm_estimator.core.model import Arr
from vdm_estimator.core.timers import TimerStats
from vdm_estimator.core.vdm import build_vdm, reset_vdm
from vdm_estimator.giinav.config import GiiNavConfig
from vdm_estimator.giinav.navigator import GiiNav
from vdm_estimator.outages import check_spans, in_outage, parse_outage
from vdm_estimator.sensor_sigma import GnssSigmas

#: flight-log key suffix -> VDM stream name
STREAMS = {
    keys.IMU: "imu",
    keys.GNSS_POS: "gnss_pos",
    keys.GNSS_VEL: "gnss_vel",
    keys.BARO: "baro",
    keys.AIRSPEED: "airspeed",
    keys.RPM: "rpm",
}
GNSS = (keys.GNSS_POS, keys.GNSS_VEL)
#: columns of the per-epoch NIS record (``nis`` in the solution; NaN: no update that epoch)
NIS_STREAMS = tuple(STREAMS.values())
N_PAD_X, N_PAD_DX = 64, 64
#: GiiNav's solution is recorded after every n-th IMU sample
GIINAV_RECORD_EVERY = 10
#: Methods ``vdmnav navigate`` can run (``docs/solution-format.md``).
ALL_METHODS = ("vdm", "vdm_full", "vdm_airspeed", "ins", "dead_reckoning")
DEFAULT_METHODS = ("vdm", "ins", "dead_reckoning")


def parse_methods(text: str) -> tuple[str, ...]:
    """``vdm,ins`` -> ("vdm", "ins"), each checked against :data:`ALL_METHODS`."""
    names = tuple(m.strip() for m in text.split(",") if m.strip())
    bad = [m for m in names if m not in ALL_METHODS]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"--methods {text!r}: unknown {bad}; choose from {','.join(ALL_METHODS)}"
        )
    return names


#: epochs per preallocated block of the recorder
_BLOCK = 4096


@dataclass
class _Recorder:
    """Final (after back-propagation) VDM solution per epoch, and per-step timing.

    Epoch rows live in preallocated blocks of :data:`_BLOCK` epochs indexed by the epoch number
    (a new block when needed), so recording an epoch copies two vectors and allocates nothing;
    a re-propagated epoch overwrites its row.
    """

    blocks: list[tuple[Arr, Arr, npt.NDArray[np.int64]]] = field(default_factory=list)
    nis_blocks: list[Arr] = field(default_factory=list)  # (BLOCK, len(NIS_STREAMS)) per block
    step_t_ns: list[int] = field(default_factory=list)
    step_epochs: list[int] = field(default_factory=list)
    step_wall_s: list[float] = field(default_factory=list)
    gii: list[tuple[int, Arr, Arr, Arr, Arr]] = field(default_factory=list)
    n_imu: int = 0
    t_first_ns: int | None = None  # epoch 0 of the first filter (a reset starts a new one)
    n_health_resets: int = 0

    def on_epoch(self, k: int, rm: ResourceManager, replay: bool) -> None:
        x, P = rm.ekf.x, rm.ekf.P
        if self.t_first_ns is None:
            self.t_first_ns = rm.t0_ns
        k = round((rm.t_ns - self.t_first_ns) / rm.period_ns)
        b, i = divmod(k, _BLOCK)
        while b >= len(self.blocks):  # x, diag(P), [t_ns, n_state, health flags, mode]
            self.blocks.append((np.full((_BLOCK, N_PAD_X), np.nan),
                                np.full((_BLOCK, N_PAD_DX), np.nan),
                                np.zeros((_BLOCK, 4), np.int64)))  # fmt: skip
            self.nis_blocks.append(np.full((_BLOCK, len(NIS_STREAMS)), np.nan))
        bx, bp, bt = self.blocks[b]
        bn = self.nis_blocks[b]
        for c, name in enumerate(NIS_STREAMS):
            st = rm.streams.get(name)
            bn[i, c] = np.nan if st is None else st.nis
        n, m = x.shape[0], P.shape[0]
        bx[i, :n] = x
        bp[i, :m] = P.diagonal()
        if bt[i, 1] > n:  # re-recorded in a smaller layout: clear the old tail
            bx[i, n:] = np.nan
            bp[i, m:] = np.nan
        bt[i, 0], bt[i, 1] = rm.t_ns, n
        hs = rm.health_status
        bt[i, 2] = 0 if hs is None else hs.flags
        bt[i, 3] = int(rm.ekf.coasting) | (self.n_health_resets << 1)

    def arrays(self) -> tuple[Arr, Arr, npt.NDArray[np.int64]]:
        """Recorded epochs in epoch order: state (K, N_PAD_X), covariance diagonal
        (K, N_PAD_DX), and (K, 4) columns t_ns, n_state, health flags, mode (bit 0 coasting,
        the rest the number of health resets so far)."""
        if not self.blocks:
            return np.zeros((0, N_PAD_X)), np.zeros((0, N_PAD_DX)), np.zeros((0, 4), np.int64)
        tn = np.concatenate([bt for _, _, bt in self.blocks])
        ks = np.nonzero(tn[:, 1])[0]
        x = np.concatenate([bx for bx, _, _ in self.blocks])[ks]
        pd = np.concatenate([bp for _, bp, _ in self.blocks])[ks]
        return x, pd, tn[ks].copy()

    def nis(self) -> Arr:
        """NIS of each recorded epoch's last update per stream of ``NIS_STREAMS`` (K, S); NaN
        where the stream had no update in that epoch."""
        if not self.blocks:
            return np.zeros((0, len(NIS_STREAMS)))
        tn = np.concatenate([bt for _, _, bt in self.blocks])
        return np.concatenate(self.nis_blocks)[np.nonzero(tn[:, 1])[0]]


def run_navigation(
    messages: Iterable[tuple[str, int, Message]],
    cfg: PlatformConfig,
    outages: list[tuple[int, int]],
    reduce_after_s: float | None = None,
    vdm_sensors: tuple[str, ...] | None = None,
    giinav_config: GiiNavConfig | None = None,
    progress: ProgressFn | None = None,
) -> dict[str, Any]:
    """Run GiiNav and the VDM filter over ``(suffix, arrival_ns, msg)``; returns raw arrays
    (``vdm_estimator.navigate_methods`` turns them into a solution file). ``progress`` is
    called with each message's ``t_ns``."""
    lever = tuple(g - i for g, i in zip(cfg.r_bG, cfg.r_bI, strict=True))
    gii = GiiNav(giinav_config or GiiNavConfig(lever_gnss=lever))  # type: ignore[arg-type]
    rec = _Recorder()
    sigmas = GnssSigmas(cfg)
    pitot = cfg.sensors["airspeed"].enabled  # a disabled sensor is used by nobody
    rm: ResourceManager | None = None
    u_last: Arr | None = None
    omega_last: Sequence[float] | None = None
    tas_last: float | None = None
    baro_last: float | None = None  # aligns the VDM's baro offset at the hand-over
    t_wall0 = time.perf_counter()
    now = 0
    resets: list[tuple[int, int]] = []  # (t_ns, health flags) of each health reset
    retired: list[ResourceManager] = []  # filters replaced by a reset (their counters)
    for suffix, now, msg in messages:
        if progress is not None:
            progress(msg.t_ns)
        if suffix in GNSS and in_outage(msg.t_ns, outages):
            continue
        if isinstance(msg, Airspeed) and not pitot:
            continue
        if isinstance(msg, ControlCommand):
            u_last = np.array(msg.u, dtype=np.float64)
            if rm is not None:
                rm.push_command(msg.t_ns, u_last)
        elif suffix in STREAMS:
            _giinav(gii, msg, rec, sigmas)
            if isinstance(msg, ImuSample):
                omega_last = msg.omega_b  # to an array at the hand-over
            if isinstance(msg, Airspeed):
                tas_last = msg.tas_mps
            if isinstance(msg, Baro):
                baro_last = msg.h_m
            if rm is not None and STREAMS[suffix] in rm.streams:
                z, R = rm.streams[STREAMS[suffix]].sensor.measurement(msg)
                rm.push_measurement(STREAMS[suffix], msg.t_ns, z, R)
        if rm is None and u_last is not None and gii.aligned and gii.ready_for_vdm():
            init = gii.initial_state_for_vdm()
            w_last = None if omega_last is None else np.array(omega_last)
            rm = build_vdm(cfg, init, u_last, w_last, tas_last, vdm_sensors, reduce_after_s,
                           baro_h=baro_last)  # fmt: skip
            rm.on_epoch = rec.on_epoch
        if rm is not None and suffix in STREAMS:  # commands never complete an epoch alone
            t = time.perf_counter()
            n = rm.step(now)
            if n:
                rec.step_t_ns.append(now)
                rec.step_epochs.append(n)
                rec.step_wall_s.append(time.perf_counter() - t)
            hs = rm.health_status
            if hs is not None and hs.reset_requested and gii.aligned and u_last is not None:
                w_last = None if omega_last is None else np.array(omega_last)
                old = rm
                rm = reset_vdm(old, cfg, gii.initial_state_for_vdm(), u_last, w_last, tas_last,
                               vdm_sensors, reduce_after_s, baro_last)  # fmt: skip
                rm.on_epoch = rec.on_epoch
                rec.n_health_resets += 1
                resets.append((old.t_ns, hs.flags))
                retired.append(old)
    if rm is not None:  # flush: let the timers of the last samples run out
        wait = max(s.timer.wait_ns for s in rm.streams.values())
        rm.step(now + wait)
    out = _solution(rec, rm, time.perf_counter() - t_wall0, retired)
    out["health_resets"] = np.array(resets, np.int64).reshape(-1, 2)
    return out


def _giinav(gii: GiiNav, msg: Message, rec: _Recorder, sigmas: GnssSigmas) -> None:
    if isinstance(msg, ImuSample):
        if msg.t_ns > gii._t_ns:  # GiiNav requires increasing IMU time
            gii.process_imu(msg.t_ns, msg.f_b, msg.omega_b)  # type: ignore[arg-type]
            rec.n_imu += 1
            if gii.aligned and rec.n_imu % GIINAV_RECORD_EVERY == 0:
                s = gii.solution()
                sig = np.sqrt(np.diag(s.covariance)[:3])
                rec.gii.append((msg.t_ns, s.lla, s.v_n, s.q_nb, sig))
    elif isinstance(msg, GnssPos):
        gii.process_gnss_pos(msg.t_ns, np.array(msg.lla), sigmas.position(msg.sigma_ned))
    elif isinstance(msg, GnssVel):
        gii.process_gnss_vel(msg.t_ns, np.array(msg.v_n), sigmas.velocity(msg.sigma_n))
    elif isinstance(msg, Airspeed):
        gii.process_airspeed(msg.t_ns, msg.tas_mps)


def _solution(
    rec: _Recorder, rm: ResourceManager | None, wall_s: float, retired: list[ResourceManager]
) -> dict[str, Any]:
    x, pd, cols = rec.arrays()
    t_ns, n_state = cols[:, 0].copy(), cols[:, 1].copy()
    g = rec.gii
    out: dict[str, Any] = {
        "t_ns": t_ns,
        "state": x,
        "cov_diag": pd,
        "n_state": n_state,
        "health": cols[:, 2].copy(),
        "mode": cols[:, 3].copy(),
        "nis": rec.nis(),
        "lla": x[:, 0:3],
        "v_n": x[:, 3:6],
        "q_nb": x[:, 6:10],
        "step_t_ns": np.array(rec.step_t_ns, np.int64),
        "step_epochs": np.array(rec.step_epochs, np.int64),
        "step_wall_s": np.array(rec.step_wall_s),
        "wall_s": np.array(wall_s),
        "giinav_t_ns": np.array([r[0] for r in g], np.int64),
        "giinav_lla": np.array([r[1] for r in g]).reshape(-1, 3),
        "giinav_v_n": np.array([r[2] for r in g]).reshape(-1, 3),
        "giinav_q_nb": np.array([r[3] for r in g]).reshape(-1, 4),
        "giinav_sigma_pos": np.array([r[4] for r in g]).reshape(-1, 3),
    }
    if rm is not None:
        # the NIS threshold of each stream's innovation test (chi-square quantile of its gate)
        out["nis_gates"] = {n: float(s.sensor.gate) for n, s in rm.streams.items()}
        st = _merged_stats([*retired, rm])
        out["stats_names"] = np.array(list(st))
        out["stats"] = np.array(
            [[s.received, s.late, s.too_old, s.duplicate, s.accepted, s.rejected, s.missed]
             for s in st.values()], np.int64)  # fmt: skip
        out["stats_full"] = {k: dataclasses.asdict(v) for k, v in st.items()}
        out["n_resets"] = sum(int(getattr(r.ekf, "n_resets", 0)) for r in [*retired, rm])
        out["switch_epochs"] = np.array([k for k, _ in rm.switch_log], np.int64)
        out["n_rollbacks"] = np.array(rm.n_rollbacks)
    return out


def _merged_stats(rms: list[ResourceManager]) -> dict[str, TimerStats]:
    """Stream counters summed over the filters of a run (a health reset starts a new one)."""
    out: dict[str, TimerStats] = {}
    for r in rms:
        for name, st in r.stats().items():
            acc = out.setdefault(name, TimerStats())
            for f in dataclasses.fields(TimerStats):
                setattr(acc, f.name, getattr(acc, f.name) + getattr(st, f.name))
    return out


def add_parser(subparsers: Any) -> None:
    """Register ``navigate`` on an argparse sub-parser collection."""
    from vdm_estimator.solution_io import solution_path

    p = subparsers.add_parser("navigate", help="run GiiNav + VDM over a recorded flight")
    p.add_argument("flight", type=Path, help="flight log (.mcap)")
    p.add_argument("--config", required=True, help="platform config (name or path)")
    p.add_argument("--outage", action="append", type=parse_outage, default=None,
                   metavar="START:DURATION", help="GNSS outage [s after t0]; repeatable; "
                   "default: the flight's own outages")  # fmt: skip
    p.add_argument("--reduce-after", type=float, default=None, help="override reduce_after_s")
    p.add_argument("--methods", type=parse_methods, default=DEFAULT_METHODS,
                   help=f"comma-separated subset of {','.join(ALL_METHODS)} "
                   f"(default {','.join(DEFAULT_METHODS)})")  # fmt: skip
    p.add_argument(
        "--imu",
        choices=("stim318", "mems"),
        default=None,
        help="IMU class for the conventional filter (default: the flight's, else stim318)",
    )
    p.add_argument("-o", "--output", type=solution_path, required=True,
                   help="solution file: .npz, .mcap (JSON, Foxglove) or .csv")  # fmt: skip
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``vdmnav navigate``."""
    from shared.flightlog import FlightLogError, read_flight
    from shared.progress import command_progress
    from vdm_estimator.config import ConfigError
    from vdm_estimator.navigate_methods import navigate_methods
    from vdm_estimator.solution_io import write_solution

    try:
        cfg = check_model(load_platform_config(args.config))
        flight = read_flight(args.flight)
    except (ConfigError, FlightLogError) as exc:
        print(f"error: {exc}")
        return 1
    for problem in flight.errors[:5]:
        print(f"warning: {problem}")
    info = flight.info
    spans = args.outage if args.outage is not None else list(info.outages)
    if args.outage is not None and info.duration_s > 0:
        check_spans(spans, info.duration_s)
    sol = navigate_methods(flight, cfg, spans, args.methods, args.reduce_after, args.imu,
                           command_progress(args.quiet))  # fmt: skip
    empty = [m for m, a in sol.methods.items() if not len(a.get("t_ns", ()))]
    if not sol.methods or len(empty) == len(sol.methods):
        print(f"error: {args.flight}: no usable data: no method produced a solution")
        return 1
    sol.meta["flight"] = str(args.flight)
    write_solution(sol, args.output)
    walls = ", ".join(f"{m} {w:.1f} s" for m, w in sol.meta["wall_s"].items())
    print(f"navigate: {', '.join(sol.methods)} over {info.duration_s:.0f} s of flight "
          f"(wall: {walls}) -> {args.output}")  # fmt: skip
    problems = diagnose(sol.meta, args.methods, set(sol.methods))
    return 2 if problems else 0


#: a VDM run unhealthy on more than this fraction of its epochs fails ``navigate``
UNHEALTHY_FAIL = 0.5


def diagnose(meta: dict[str, Any], requested: Sequence[str], produced: set[str]) -> list[str]:
    """Print each VDM run's integrity diagnostics (resets, gate rejections per sensor, time
    unhealthy) on stderr; returns the problems that make ``navigate`` exit non-zero: a requested
    method without a solution, or a VDM run unhealthy most of the flight."""
    import sys

    problems = [f"method {m!r} produced no solution" for m in requested if m not in produced]
    for name, h in meta.get("health", {}).items():
        st = meta.get("stats", {}).get(name, {})
        rej = ", ".join(
            f"{s} {v['rejected']}/{v['accepted'] + v['rejected']}"
            for s, v in st.items() if v.get("accepted", 0) + v.get("rejected", 0)
        )  # fmt: skip
        flagged = ", ".join(f"{k} {100 * v:.0f} %" for k, v in h["flags"].items() if v > 0)
        held = "".join(f"; {s} withheld {v['withheld']}/{v['received']} (not validated)"
                       for s, v in st.items() if v.get("withheld", 0))  # fmt: skip
        print(f"navigate: {name}: health resets {len(h['resets'])}, guard resets "
              f"{h['guard_resets']}, unhealthy {100 * h['unhealthy_fraction']:.1f} % of "
              f"{h['epochs']} epochs ({flagged or 'no flag'}); gate rejections {rej}{held}",
              file=sys.stderr)  # fmt: skip
        if h["unhealthy_fraction"] > UNHEALTHY_FAIL:
            problems.append(f"{name} unhealthy {100 * h['unhealthy_fraction']:.0f} % of the flight")
    for p in problems:
        print(f"navigate: error: {p}", file=sys.stderr)
    meta["problems"] = problems
    return problems
