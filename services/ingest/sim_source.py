"""The live-simulator source of the ingest service (``--sim SCENARIO``).

A :class:`~vdm_estimator.sim.live.LiveSim` flies the scenario in chunks of ``--sim-chunk``
flight seconds (default 0.5 s) as the paced publisher asks for samples: the messages of a chunk
are published paced by their log time divided by ``--speed`` (the replay pacing of
:func:`services.ingest.service.replay`, outage commands handled between samples, the outage gate
applied as for a replay). The next chunk is flown when the publisher reaches it, so the first
sample of a chunk goes out late by that chunk's compute time (a few ms; the pacing is absolute,
it does not drift). Status: counter ``chunks``, metrics ``sim_time_s``, ``sim_duration_s``,
``chunk_ms_mean``, ``chunk_ms_max``, ``sim_x_realtime`` (flight seconds flown per second of
compute).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator

from services.ingest.service import Ingest, Sample, replay
from shared.service import ServiceConfig
from vdm_estimator.sim.live import LiveSim
from vdm_estimator.sim.runner import SimSettings, SimulationError

log = logging.getLogger(__name__)

DEFAULT_CHUNK_S = 0.5


def sim_samples(svc: Ingest, sim: LiveSim, chunk_s: float) -> Iterator[Sample]:
    """The flight's samples, flown ``chunk_s`` [s] at a time, with the status counters kept up
    to date. A crash of the simulated aircraft ends the samples (logged, counter
    ``sim_crashed``)."""
    compute_s = 0.0
    svc.counters.setdefault("chunks", 0)
    svc.metrics["sim_duration_s"] = sim.duration_s
    while not sim.done and not svc.stop.is_set():
        t0 = time.perf_counter()
        try:
            items = sim.advance(chunk_s)
        except SimulationError as exc:
            svc.count("sim_crashed")
            log.error("live simulator stopped: %s", exc)
            return
        dt = time.perf_counter() - t0
        compute_s += dt
        svc.counters["chunks"] = sim.chunks
        m = svc.metrics
        m["sim_time_s"] = sim.t_s
        m["chunk_ms_mean"] = 1e3 * compute_s / sim.chunks
        m["chunk_ms_max"] = max(m.get("chunk_ms_max", 0.0), 1e3 * dt)
        m["sim_x_realtime"] = sim.t_s / compute_s if compute_s > 0 else 0.0
        yield from items


def settings_of(config: ServiceConfig) -> tuple[str, SimSettings, float]:
    """(scenario, settings, chunk [s]) from the options ``sim``, ``seed``, ``duration``,
    ``sim_chunk``; ``ValueError`` naming the option for a bad value."""
    scenario = str(config.get("sim"))
    duration = config.get("duration")
    if duration is not None and not float(duration) > 0.0:
        raise ValueError(f"ingest --duration must be > 0 s, got {duration}")
    chunk = float(config.get("sim_chunk", DEFAULT_CHUNK_S))
    if not 0.0 < chunk <= 60.0:
        raise ValueError(f"ingest --sim-chunk must be in (0, 60] s, got {chunk}")
    st = SimSettings(seed=int(config.get("seed", 0)),
                     duration_s=None if duration is None else float(duration))  # fmt: skip
    return scenario, st, chunk


def run_sim(svc: Ingest, config: ServiceConfig) -> int:
    """Fly and publish the configured scenario until its end or the stop event; returns the
    number of samples published."""
    scenario, st, chunk = settings_of(config)
    t0 = time.perf_counter()
    sim = LiveSim(scenario, st)
    log.info("live simulator %s seed %d: %.0f s of flight, set up in %.2f s", scenario, st.seed,
             sim.duration_s, time.perf_counter() - t0)  # fmt: skip
    return replay(svc, sim_samples(svc, sim, chunk), float(config.get("speed", 1.0)))
