"""The VDM service predicts ahead only when it has caught up (services.vdm.service.flush).

While samples wait in its inbox the predicted epochs would be late anyway: the filter's own
epochs go out on ``nav/vdm`` and the prediction (40 % of the service's work, measured) is
skipped, so a service that fell behind catches up instead of dropping samples."""

from __future__ import annotations

import argparse

import pytest
import zenoh

from services.vdm.predictor import Predictor
from services.vdm.service import VdmService
from shared import keys
from shared.service import ServiceConfig
from shared.zenoh_session import ZenohSettings
from vdm_estimator.bench import TruthInit
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.synthetic import SyntheticFlight, simulate
from vdm_estimator.core.vdm import build_vdm
from vdm_estimator.platforms import load_platform


@pytest.fixture(scope="module")
def flight() -> SyntheticFlight:
    return simulate(load_platform(load_platform_config("tp2")), 3.0, seed=3, settle_s=5.0)


def _fly(
    svc: VdmService, fl: SyntheticFlight, backlog: int, client: ZenohSettings
) -> tuple[int, int]:
    """Feed the flight through ``svc`` (GNSS withheld after 1 s, so the filter waits for it and
    the predictor has epochs to predict), flushing after each sample as the spin loop does with
    ``backlog`` samples waiting; returns (predicted, published)."""
    cfg = load_platform_config("tp2")
    rm = build_vdm(cfg, TruthInit(load_platform(cfg), fl, 0), fl.u[0], reduce_after_s=-1.0)
    rm.on_epoch = svc._on_epoch
    svc.rm, svc.pred = rm, Predictor(rm)
    svc.backlog = lambda: backlog  # type: ignore[method-assign]
    t_cut = rm.t0_ns + 1_000_000_000
    for s, t, m in fl.messages:
        if t <= rm.t0_ns or (s in (keys.GNSS_POS, keys.GNSS_VEL) and t > t_cut):
            continue
        svc.feed(s, m)
        svc.flush()
    return svc.counters["predicted"], svc.counters["published"]


@pytest.mark.parametrize("backlog", [0, 5])
def test_prediction_only_when_caught_up(
    flight: SyntheticFlight, client_settings: ZenohSettings, backlog: int
) -> None:
    with zenoh.open(client_settings.to_config()) as s:
        config = ServiceConfig(name="vdm", zenoh=client_settings,
                               args=argparse.Namespace(platform="tp2"))  # fmt: skip
        with VdmService(s, config) as svc:
            predicted, published = _fly(svc, flight, backlog, client_settings)
            skipped = svc.counters.get("predict_skipped", 0)
    assert published > 150  # every epoch goes out on nav/vdm once either way
    if backlog == 0:
        assert predicted > 20 and skipped == 0  # waiting for GNSS: epochs predicted ahead
    else:
        assert predicted == 0 and skipped > 150  # behind: the filter's own epochs only
