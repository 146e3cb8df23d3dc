"""Time sync: RLS clock model on synthetic clocks, and the service as a subprocess."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import zenoh
from svc_helpers import matching, query_status, spawn_service, stop_service, wait_for

from services.time_sync.rls import NS, ClockModel
from shared import keys
from shared.messages import ControlCommand, ControlCommandRaw, Status, TimeSync, decode, encode
from shared.service import alive_key

T_AP0 = 987_654_321_000
T_G0 = 1_400_000_000 * NS
OFFSET_NS = 250_000_000
DRIFT = 100e-6


def true_gps(t_ap: int) -> int:
    """Synthetic truth: 0.25 s offset and 100 ppm drift."""
    return T_G0 + OFFSET_NS + round((1 + DRIFT) * (t_ap - T_AP0))


def pairs(n: int, seed: int = 3, outlier_every: int = 40) -> list[tuple[int, int]]:
    """1 Hz clock pairs with 1 ms Gaussian jitter and a 200 ms outlier every ``outlier_every``."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        t_ap = T_AP0 + k * NS + int(rng.integers(0, 1000))
        noise = rng.normal(0.0, 1e-3) + (0.2 if k % outlier_every == 7 else 0.0)
        out.append((t_ap, true_gps(t_ap) + round(noise * NS)))
    return out


def test_rls_error_below_1ms_with_drift_jitter_outliers() -> None:
    m = ClockModel()
    worst = 0.0
    for k, (t_ap, t_g) in enumerate(pairs(900)):
        m.update(t_ap, t_g)
        if k >= 20:  # after 20 s of pairs
            q = t_ap + NS // 3
            worst = max(worst, abs(m.to_gps_ns(q) - true_gps(q)) / 1e6)
    assert worst <= 1.0, worst
    assert m.rejected >= 900 // 40 - 1  # the 200 ms outliers
    assert abs(m.scale_ppm - 100.0) < 5.0


def test_rls_restarts_after_clock_jump() -> None:
    m = ClockModel(reset_after=10)
    for t_ap, t_g in pairs(60, outlier_every=10**9):
        m.update(t_ap, t_g)
    jump = 5 * NS  # the autopilot clock jumps back (reboot)
    for t_ap, t_g in pairs(60, outlier_every=10**9)[:30]:
        m.update(t_ap + 61 * NS - jump, t_g + 61 * NS)
    assert m.resets == 1
    q = T_AP0 + 80 * NS - jump  # after the jump: t_gps = true_gps(t_ap - 61 s + jump) + 61 s
    assert abs(m.to_gps_ns(q) - (true_gps(q - 61 * NS + jump) + 61 * NS)) < 2 * NS // 1000


def test_rls_rejects_bad_parameters() -> None:
    with pytest.raises(ValueError, match="sigma_s"):
        ClockModel(sigma_s=0.0)
    with pytest.raises(ValueError, match="fewer than 5"):
        ClockModel().to_gps_ns(0)


def test_time_sync_service_subprocess(session: zenoh.Session, router_endpoint: str) -> None:
    proc = spawn_service("time_sync", router_endpoint)
    try:
        cc: list[ControlCommand] = []
        models: list[Status] = []
        lock = threading.Lock()

        def on(sample: zenoh.Sample) -> None:
            msg = decode(sample.payload.to_bytes())
            with lock:
                (cc if isinstance(msg, ControlCommand) else models).append(msg)  # type: ignore[arg-type]

        _s1 = session.declare_subscriber(keys.key(keys.CC), on)
        _s2 = session.declare_subscriber(keys.key(keys.TIME_MODEL), on)
        assert wait_for(
            lambda: list(session.liveliness().get(alive_key("time_sync"), timeout=1)), 20
        )
        block = zenoh.CongestionControl.BLOCK
        p_sync = session.declare_publisher(keys.key(keys.TIME_SYNC), congestion_control=block)
        p_cc = session.declare_publisher(keys.key(keys.CC_RAW), congestion_control=block)
        assert wait_for(lambda: matching(p_sync) and matching(p_cc))
        sent: list[int] = []
        for k, (t_ap, t_g) in enumerate(pairs(120)):
            p_sync.put(encode(TimeSync(t_ns=t_g, source="px4", t_ap_ns=t_ap)))
            for j in range(5):  # 5 commands per pair interval (autopilot time)
                t_c = t_ap + j * NS // 5
                sent.append(t_c)
                p_cc.put(encode(ControlCommandRaw(0, "px4", t_c, (0.5, 0.0, 0.1, 0.0))))
            if k == 60:
                p_cc.put(b"\xc1not msgpack")
            time.sleep(0.002)  # keys are ordered per key only: keep pairs ahead of commands
        assert wait_for(lambda: len(cc) == len(sent), 20), (len(cc), len(sent))
        errs = [abs(c.t_ns - true_gps(t)) / 1e6 for c, t in zip(cc, sent, strict=True)]
        assert max(errs[100:]) <= 1.0  # after the first 20 s of pairs
        assert models[-1].metrics["scale_ppm"] == pytest.approx(100.0, abs=5.0)

        def counters() -> dict[str, int]:
            st = query_status(session, "time_sync")
            assert isinstance(st, Status)
            return st.counters

        # status is refreshed once a second
        assert wait_for(lambda: counters().get("pairs") == 120 and counters()["rejected"] == 1, 5)
    finally:
        rc, err = stop_service(proc)
    assert rc == 0, err
