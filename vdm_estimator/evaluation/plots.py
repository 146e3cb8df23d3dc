"""PNG plots of an evaluation (matplotlib, Agg backend): outage trajectories in a local frame
(as the paper's Fig. 5-6), horizontal error against time (Fig. 6d), state dimension and step
timing, wind and coefficient estimates with their 1-sigma bounds, and the VDM's health timeline
(integrity flags, coasting, outages, health resets, state dimension) and its NIS per stream
against the gates."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from shared import earth  # noqa: E402
from vdm_estimator.evaluation.cli_helpers import solution_trajectories  # noqa: E402
from vdm_estimator.evaluation.metrics import NS, errors_at_reference  # noqa: E402
from vdm_estimator.evaluation.report import METHOD_LABELS  # noqa: E402
from vdm_estimator.evaluation.trajectory import Trajectory  # noqa: E402
from vdm_estimator.solution import Solution  # noqa: E402

COLOURS = {
    "reference": "black",
    "vdm": "tab:purple",
    "vdm_full": "tab:cyan",
    "vdm_airspeed": "tab:green",
    "ins": "tab:red",
    "dead_reckoning": "tab:orange",
    "giinav": "tab:gray",
}


def _save(fig: plt.Figure, path: Path, dpi: int = 110) -> None:
    """Lay out, write and close one figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def _outage_trajectories(
    trajs: dict[str, Trajectory], ref: Trajectory, t_a: int, t_b: int, path: Path, title: str
) -> None:
    fig, ax = plt.subplots(figsize=(7, 6))
    w = ref.window(t_a, t_b)
    origin = w.lla[0]
    ned = earth.lla_to_ned_many(w.lla, origin)
    ax.plot(ned[:, 1], ned[:, 0], color="black", lw=2, label="reference")
    for name, tr in trajs.items():
        if name == "giinav":
            continue
        s = tr.window(t_a, t_b)
        if len(s.t_ns) == 0:
            continue
        p = earth.lla_to_ned_many(s.lla, origin)
        ax.plot(
            p[:, 1], p[:, 0], color=COLOURS.get(name), lw=1.2, label=METHOD_LABELS.get(name, name)
        )
    ax.plot([0], [0], "ko", label="outage start")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_title(title)
    ax.axis("equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    _save(fig, path)


def _error_vs_time(
    trajs: dict[str, Trajectory],
    ref: Trajectory,
    outages: Sequence[tuple[float, float]],
    t0_ns: int,
    path: Path,
) -> None:
    fig, ax = plt.subplots(figsize=(10, 4.5))
    t_min = (ref.t_ns - t0_ns) / NS / 60.0
    for name, tr in trajs.items():
        e_h, _ = errors_at_reference(tr, ref)
        ax.semilogy(
            t_min,
            np.maximum(e_h, 1e-2),
            color=COLOURS.get(name),
            lw=1,
            label=METHOD_LABELS.get(name, name),
        )
    for start_s, dur_s in outages:
        ax.axvspan(start_s / 60, (start_s + dur_s) / 60, color="grey", alpha=0.15)
    ax.set_xlabel("flight time [min] (shaded: GNSS outage)")
    ax.set_ylabel("horizontal error [m]")
    ax.set_title("Horizontal position error against the reference")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", fontsize=8)
    _save(fig, path)


def _state_and_timing(sol: Solution, t0_ns: int, path: Path) -> bool:
    v = sol.methods.get("vdm")
    if v is None or "n_state" not in v or "step_ms" not in v:
        return False
    t = (v["t_ns"] - t0_ns) / NS / 60.0
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
    a1.step(t, v["n_state"], where="post", color="tab:purple")
    a1.set_ylabel("state dimension")
    a1.grid(alpha=0.3)
    a2.plot(t, v["step_ms"], ".", ms=1, color="tab:blue")
    a2.set_ylabel("step time [ms]")
    a2.set_xlabel("flight time [min]")
    a2.set_yscale("log")
    a2.grid(alpha=0.3, which="both")
    a1.set_title("VDM state dimension and per-step processing time")
    _save(fig, path)
    return True


def _health(sol: Solution, outages: Sequence[tuple[float, float]], t0_ns: int,
            path: Path) -> bool:  # fmt: skip
    """Health timeline of the VDM (as Flight Review's estimator-status panels): one row per
    integrity flag (``core/health.py``) where it is set, coasting, the GNSS outages, the health
    resets and the state dimension (47 -> 26 reduction)."""
    from vdm_estimator.core.health import ADVISORY, FLAGS

    v = sol.methods.get("vdm")
    if v is None or "health" not in v or "mode" not in v:
        return False
    t = (v["t_ns"] - t0_ns) / NS / 60.0
    flags = np.asarray(v["health"], dtype=np.int64)
    mode = np.asarray(v["mode"], dtype=np.int64)
    names = list(FLAGS)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 1]})  # fmt: skip
    rows = [*names, "coasting", "GNSS outage"]
    for i, name in enumerate(names):
        on = (flags & FLAGS[name]) != 0
        colour = "tab:orange" if FLAGS[name] & ADVISORY else "tab:red"
        a1.fill_between(t, i - 0.4, i + 0.4, where=on, step="post", color=colour, lw=0)
    i_c = len(names)
    a1.fill_between(t, i_c - 0.4, i_c + 0.4, where=(mode & 1) != 0, step="post",
                    color="tab:blue", lw=0)  # fmt: skip
    for start_s, dur_s in outages:
        a1.fill_between([start_s / 60.0, (start_s + dur_s) / 60.0], i_c + 0.6, i_c + 1.4,
                        color="tab:gray", lw=0)  # fmt: skip
    resets = mode >> 1
    for k in np.nonzero(np.diff(resets) > 0)[0]:
        a1.axvline(t[k + 1], color="black", lw=0.8, ls="--")
    a1.set_yticks(range(len(rows)), rows, fontsize=8)
    a1.set_ylim(-0.6, len(rows) - 0.4)
    a1.grid(alpha=0.3, axis="x")
    a1.set_title(f"VDM health (red: a flag that resets, orange: advisory; dashed: health "
                 f"resets, {int(resets.max(initial=0))} in all)")  # fmt: skip
    if "n_state" in v:
        a2.step(t, v["n_state"], where="post", color="tab:purple")
    a2.set_ylabel("states")
    a2.set_xlabel("flight time [min]")
    a2.grid(alpha=0.3)
    _save(fig, path)
    return True


def _innovations(sol: Solution, outages: Sequence[tuple[float, float]], t0_ns: int,
                 path: Path) -> bool:  # fmt: skip
    """NIS of each stream the VDM fused, per epoch, against its gate (as PX4's
    ``ecl_ekf_analysis`` test ratios): one panel per stream, log scale, GNSS outages shaded.
    Points above the gate were rejected (or force-fused by the recovery)."""
    v = sol.methods.get("vdm")
    names = sol.meta.get("nis_streams")
    if v is None or "nis" not in v or not names:
        return False
    nis = np.asarray(v["nis"], dtype=float)
    used = [i for i in range(nis.shape[1]) if np.isfinite(nis[:, i]).any()]
    if not used:
        return False
    t = (v["t_ns"] - t0_ns) / NS / 60.0
    gates = sol.meta.get("nis_gates", {})
    fig, axes = plt.subplots(len(used), 1, figsize=(10, 1.8 * len(used) + 0.8), sharex=True,
                             squeeze=False)  # fmt: skip
    for ax, i in zip(axes[:, 0], used, strict=True):
        name = names[i]
        ok = np.isfinite(nis[:, i]) & (nis[:, i] > 0)
        ax.plot(t[ok], nis[ok, i], ".", ms=1, color="tab:blue")
        if name in gates:
            ax.axhline(gates[name], color="tab:red", lw=1, label="gate")
            above = ok & (nis[:, i] > gates[name])
            ax.set_title(f"{name}: {np.count_nonzero(above)} of {np.count_nonzero(ok)} epochs "
                         "above the gate", fontsize=9, loc="left")  # fmt: skip
        for start_s, dur_s in outages:
            ax.axvspan(start_s / 60.0, (start_s + dur_s) / 60.0, color="tab:gray", alpha=0.2)
        ax.set_yscale("log")
        ax.set_ylabel("NIS")
        ax.grid(alpha=0.3, which="both")
    axes[-1, 0].set_xlabel("flight time [min]")
    fig.suptitle("VDM normalised innovation squared per stream (grey: GNSS outages)")
    _save(fig, path)
    return True


def _wind(sol: Solution, ref: Trajectory, t0_ns: int, path: Path) -> bool:
    v = sol.methods.get("vdm")
    if v is None or "wind_n" not in v:
        return False
    t = (v["t_ns"] - t0_ns) / NS / 60.0
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    for k, (ax, label) in enumerate(zip(axes, ("north", "east", "down"), strict=True)):
        ax.plot(t, v["wind_n"][:, k], color="tab:purple", lw=1, label="VDM estimate")
        if "wind_sigma" in v:
            s = v["wind_sigma"][:, k]
            ax.fill_between(
                t,
                v["wind_n"][:, k] - s,
                v["wind_n"][:, k] + s,
                color="tab:purple",
                alpha=0.2,
                label="1 sigma",
            )
        if ref.wind_n is not None:
            ax.plot(
                (ref.t_ns - t0_ns) / NS / 60.0,
                ref.wind_n[:, k],
                color="black",
                lw=0.6,
                label="truth",
            )
        ax.set_ylabel(f"wind {label} [m/s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("flight time [min]")
    _save(fig, path)
    return True


def _coefficients(sol: Solution, t0_ns: int, path: Path) -> bool:
    v = sol.methods.get("vdm")
    names = sol.meta.get("coef_names")
    if v is None or "coef" not in v or not names:
        return False
    n = len(names)
    cols = 4
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(14, 2.2 * rows), sharex=True)
    t = (v["t_ns"] - t0_ns) / NS / 60.0
    truth = sol.meta.get("coef_truth", {})
    for i, ax in enumerate(np.ravel(axes)):
        if i >= n:
            ax.axis("off")
            continue
        c = v["coef"][:, i]
        ax.plot(t, c, color="tab:purple", lw=1)
        if "coef_sigma" in v:
            s = v["coef_sigma"][:, i]
            ax.fill_between(t, c - s, c + s, color="tab:purple", alpha=0.2)
        if names[i] in truth:
            ax.axhline(truth[names[i]], color="black", lw=0.8, ls="--")
        ax.set_title(names[i], fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("Aerodynamic coefficient estimates (1 sigma band; dashed: truth mapping)")
    _save(fig, path, dpi=100)
    return True


def write_plots(
    sol: Solution,
    ref: Trajectory,
    outages: Sequence[tuple[float, float]],
    t0_ns: int,
    out_dir: Path,
) -> list[Path]:
    """Write every plot that the solution's content allows; returns the files written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    trajs = solution_trajectories(sol)
    written = []
    for i, (start_s, dur_s) in enumerate(outages):
        t_a = t0_ns + int(start_s * NS)
        t_b = t_a + int(dur_s * NS)
        p = out_dir / f"outage{i + 1}_trajectory.png"
        _outage_trajectories(
            trajs,
            ref,
            t_a,
            t_b,
            p,
            f"GNSS outage {i + 1}: {start_s / 60:.1f} min + {dur_s / 60:.1f} min",
        )
        written.append(p)
    p = out_dir / "horizontal_error.png"
    _error_vs_time(trajs, ref, outages, t0_ns, p)
    written.append(p)
    for fn, name in ((_state_and_timing, "state_timing.png"), (_coefficients, "coefficients.png")):
        if fn(sol, t0_ns, out_dir / name):
            written.append(out_dir / name)
    if _wind(sol, ref, t0_ns, out_dir / "wind.png"):
        written.append(out_dir / "wind.png")
    if _health(sol, outages, t0_ns, out_dir / "health.png"):
        written.append(out_dir / "health.png")
    if _innovations(sol, outages, t0_ns, out_dir / "innovations.png"):
        written.append(out_dir / "innovations.png")
    return written
