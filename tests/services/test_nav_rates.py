"""Body rates in the wire solution: the VDM's angular-velocity state, GiiNav's gyro - bias."""

from __future__ import annotations

import numpy as np

from services.giinav.service import nav_solution as giinav_solution
from services.vdm.output import nav_solution as vdm_solution
from shared.messages import NavSolution, decode, encode
from vdm_estimator.bench import TruthInit, replay
from vdm_estimator.config import load_platform_config
from vdm_estimator.core.synthetic import simulate
from vdm_estimator.core.vdm import build_vdm
from vdm_estimator.giinav.navigator import GiiNavSolution
from vdm_estimator.platforms import load_platform


def test_vdm_solution_carries_the_estimated_body_rate() -> None:
    cfg = load_platform_config("tp2")
    pl = load_platform(cfg)
    fl = simulate(pl, 12.0, seed=1, settle_s=2.0)
    init = TruthInit(pl, fl, 0)
    rm = build_vdm(cfg, init, fl.u[0], reduce_after_s=-1.0)
    replay(rm, fl, int(fl.t_ns[-1]))
    sol = vdm_solution(rm.ekf, rm.t_ns, "vdm")
    k = int(np.argmin(np.abs(fl.t_ns - rm.t_ns)))
    truth = fl.x[k, pl.layout.sx("omega")]
    assert np.max(np.abs(truth)) > 0.01  # the synthetic flight turns: a rate to get right
    assert np.allclose(sol.omega_b, truth, atol=0.02), (sol.omega_b, truth)
    back = decode(encode(sol))
    assert isinstance(back, NavSolution) and back.omega_b == sol.omega_b


def test_giinav_solution_body_rate_is_gyro_minus_bias() -> None:
    z3 = np.zeros(3)
    s = GiiNavSolution(
        5, np.array([0.8, 0.1, 100.0]), z3, np.array([1.0, 0, 0, 0]), z3,
        np.array([0.001, -0.002, 0.003]), np.eye(15), True,
    )  # fmt: skip
    sol = giinav_solution(s, "giinav", (0.1, 0.2, -0.3))
    assert np.allclose(sol.omega_b, (0.099, 0.202, -0.303))
    assert giinav_solution(s, "giinav").omega_b == (0.0, 0.0, 0.0)


def test_old_solutions_without_body_rate_still_decode() -> None:
    import msgpack

    sol = NavSolution(1, "x", (0.8, 0.1, 1.0), (0.0,) * 3, (1.0, 0.0, 0.0, 0.0), (1.0,) * 3,
                      (1.0,) * 3, (0.1,) * 3, (0.0,) * 3, 30, "full")  # fmt: skip
    body = msgpack.unpackb(encode(sol))
    del body["omega_b"]
    old = decode(msgpack.packb(body))
    assert isinstance(old, NavSolution) and old.omega_b == (0.0, 0.0, 0.0)
