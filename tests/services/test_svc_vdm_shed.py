"""Under overload the VDM service degrades by design (services/vdm/shed.py): a backlog in its
inbox makes it run every n-th epoch, dropping the skipped epochs' commands and IMU whole, never
the IMU of an epoch it predicts and never a GNSS fix, and it says so (the ``overload`` health
bit on ``nav/vdm``, ``shed_*`` counters, the ``span`` metric); once caught up it runs every
epoch again. The samples reach it over a real Zenoh session."""

from __future__ import annotations

import argparse
import threading

import numpy as np
import pytest
import zenoh
from svc_helpers import matching, wait_for

from services.vdm.predictor import Predictor
from services.vdm.service import VdmService
from services.vdm.shed import ShedPolicy
from shared import keys
from shared.earth import lla_to_ned
from shared.messages import NavSolution, decode, encode
from shared.service import MAX_BATCH, ServiceConfig
from shared.zenoh_session import ZenohSettings
from vdm_estimator.bench import TruthInit
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.health import OVERLOAD
from vdm_estimator.core.synthetic import SyntheticFlight, simulate
from vdm_estimator.core.vdm import build_vdm
from vdm_estimator.platforms import load_platform

INBOX = 1_500
TAIL = 150  # samples sent once the service has caught up (run every epoch again)


@pytest.fixture(scope="module")
def flight() -> SyntheticFlight:
    return simulate(load_platform(load_platform_config("tp2")), 6.0, seed=4, settle_s=5.0)


class NavLog:
    """``nav/vdm`` solutions received (stamp, health bits, position)."""

    def __init__(self, session: zenoh.Session) -> None:
        self.sols: list[NavSolution] = []
        self.lock = threading.Lock()

        def on(sample: zenoh.Sample) -> None:
            msg = decode(sample.payload.to_bytes())
            with self.lock:
                self.sols.append(msg)  # type: ignore[arg-type]

        self._sub = session.declare_subscriber(keys.key(keys.NAV_VDM), on)


def _drain(svc: VdmService) -> None:
    while svc.backlog():
        svc.spin(svc.handle, 0.05, svc.flush)
    svc.spin(svc.handle, 0.2, svc.flush)


def test_overloaded_vdm_sheds_whole_epochs_and_says_so(
    flight: SyntheticFlight, client_settings: ZenohSettings
) -> None:
    cfg = load_platform_config("tp2")
    rm = build_vdm(cfg, TruthInit(load_platform(cfg), flight, 0), flight.u[0],
                   reduce_after_s=-1.0)  # fmt: skip
    msgs = [(s, t, m) for s, t, m in flight.messages if t > rm.t0_ns]
    burst, tail = msgs[:-TAIL], msgs[-TAIL:]
    # the first flush (after MAX_BATCH samples) finds the inbox over half full, never full
    assert len(burst) - MAX_BATCH > 0.5 * INBOX and len(msgs) < INBOX
    with zenoh.open(client_settings.to_config()) as s:
        args = argparse.Namespace(platform="tp2", inbox_size=INBOX)
        config = ServiceConfig(name="vdm", zenoh=client_settings, args=args)
        with VdmService(s, config) as svc:
            rm.on_epoch = svc._on_epoch
            svc.rm, svc.pred = rm, Predictor(rm)
            nav = NavLog(s)
            with zenoh.open(client_settings.to_config()) as src:
                pubs = {k: src.declare_publisher(keys.key(k)) for k in {m[0] for m in msgs}}
                assert wait_for(lambda: all(matching(p) for p in pubs.values()), 10.0)
                # Given a burst the service could not keep up with (it was busy: not spinning)
                for suffix, _, m in burst:
                    pubs[suffix].put(encode(m))
                assert wait_for(lambda: svc.backlog() == len(burst), 20.0)
                # When it drains it, and then gets the rest of the flight as it comes
                _drain(svc)
                shed_epochs = rm.n_shed_epochs
                for suffix, _, m in tail:
                    pubs[suffix].put(encode(m))
                    svc.spin(svc.handle, 0.02, svc.flush)
                _drain(svc)
            st = svc.status()
    imu = rm.stats()["imu"]
    # Then it shed whole epochs (every 4th: the burst filled half the inbox), each epoch once ...
    assert svc.counters["dropped"] == 0
    assert shed_epochs > 100 and st.counters["shed_samples"] == imu.shed > 100
    with nav.lock:
        sols = list(nav.sols)
    shed = [x for x in sols if x.health & OVERLOAD]
    assert len(shed) > 30
    steps = np.round(np.diff([x.t_ns for x in sols]) / rm.period_ns).astype(int)
    assert steps.min() >= 1 and steps.max() == 4  # (shorter spans where a burst ends)
    # ... each epoch it predicted had its own IMU sample; no GNSS fix was lost ...
    n_imu = sum(1 for s_, _, _ in msgs if s_ == keys.IMU)
    assert imu.accepted + imu.rejected + imu.shed == n_imu
    gp = rm.stats()["gnss_pos"]
    n_gnss = sum(1 for s_, _, _ in msgs if s_ == keys.GNSS_POS)
    assert gp.accepted + gp.rejected == n_gnss and gp.shed == 0
    # ... it ran every epoch again once caught up, and said so throughout
    assert not any(x.health & OVERLOAD for x in sols[-50:]) and set(steps[-49:]) == {1}
    assert svc.shed.span == 1 and st.metrics["span"] == 1.0
    # ... and the shed solution still follows the truth
    ref = flight.x[:, :3]
    k = np.searchsorted(flight.t_ns, [x.t_ns for x in shed])
    k = np.minimum(k, len(flight.t_ns) - 1)
    err = [float(np.linalg.norm(lla_to_ned(np.array(x.lla), ref[i])[:2]))
           for x, i in zip(shed, k, strict=True)]  # fmt: skip
    assert max(err) < 2.0


def test_policy_grows_with_the_backlog_and_resets_when_caught_up() -> None:
    p = ShedPolicy(1000)
    assert p.update(100) == 1  # 10 %: under HIGH
    assert p.update(300) == 2 and p.update(600) == 4 and p.update(900) == 8
    assert p.update(300) == 8  # hysteresis: only the drained inbox brings every epoch back
    assert p.update(19) == 1
    assert ShedPolicy(1000, max_span=2).update(900) == 2
    with pytest.raises(ValueError, match="low < high"):
        ShedPolicy(1000, low=0.3, high=0.2)
