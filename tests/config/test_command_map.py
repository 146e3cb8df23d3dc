"""Eq. (5) with a measured command table (``actuators[i].map``) in place of gain and offset."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import yaml

from vdm_estimator.config import CONFIG_DIR, ConfigError, PlatformConfig, parse_platform_config
from vdm_estimator.identify.preprocess import simulate_actuators
from vdm_estimator.platforms import load_platform
from vdm_estimator.platforms.base import actuator_steady_state

#: propeller speed of a bench test [rev/s] per throttle: growing like throttle^(1/3)
THROTTLE = [0.0, 0.1, 0.3, 0.6, 1.0]
SPEED = [0.0, 60.0, 87.0, 109.0, 130.0]


def _raw() -> Any:
    return yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())


def _with_map(data: Any, index: int, command: list[float], value: list[float], unit: str) -> Any:
    act = data["actuators"][index]
    del act["gain"], act["offset"]
    act["map"] = {"command": command, "value": value, "unit": unit, "description": "bench test",
                  "source": "test"}  # fmt: skip
    return data


def _mapped_cfg() -> PlatformConfig:
    return parse_platform_config(_with_map(_raw(), 0, THROTTLE, SPEED, "rev/s"), "cfg.yaml")


def test_table_is_piecewise_linear_and_held_at_its_ends() -> None:
    cfg = _mapped_cfg()
    n = cfg.actuators[0]
    assert n.map is not None and (n.gain, n.offset) == (1.0, 0.0)
    assert float(n.target(0.3)) == pytest.approx(87.0)
    assert float(n.target(0.45)) == pytest.approx(98.0)  # halfway between 87 and 109
    assert float(n.target(1.2)) == pytest.approx(130.0)  # full power
    assert float(n.target(-0.1)) == pytest.approx(0.0)
    u = np.array([0.45, 0.1, -0.2, 0.05])
    steady = actuator_steady_state(cfg, u)
    de = cfg.actuators[2]
    assert steady[0] == pytest.approx(98.0) and steady[2] == pytest.approx(de.gain * -0.2)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["actuators"][0].__setitem__("gain", {"value": 1.0, "unit": "rev/s",
                                                          "description": "x"}),
         r"actuators\[0\]\.map: give either 'map' or 'gain' and 'offset', not both"),
        (lambda d: d["actuators"][0]["map"].__setitem__("command", [0.0, 0.5, 0.4, 0.6, 1.0]),
         r"actuators\[0\]\.map\.command: must be strictly increasing"),
        (lambda d: d["actuators"][0]["map"].__setitem__("command", [0.0, 1.0]),
         r"actuators\[0\]\.map: expected 'command' and 'value' lists of the same length"),
        (lambda d: d["actuators"][0]["map"].__setitem__("unit", "rad"),
         r"actuators\[0\]\.map: unit 'rad' is not the expected 'rev/s'"),
        (lambda d: d["actuators"][0]["map"].__setitem__("comand", [0.0]),
         r"actuators\[0\]\.map: unknown field\(s\) \['comand'\]"),
    ],
)  # fmt: skip
def test_bad_table_is_an_error_naming_the_key(edit: Any, match: str) -> None:
    data = _with_map(_raw(), 0, THROTTLE, SPEED, "rev/s")
    edit(data)
    with pytest.raises(ConfigError, match=match):
        parse_platform_config(data, "cfg.yaml")


def test_linear_table_is_the_papers_map() -> None:
    """A two-point table through eq. (5)'s linear map gives the same dynamics (the generated
    code is fed ``g(u)`` with gain 1 and offset 0) and the same identification input."""
    lin = parse_platform_config(_raw(), "cfg.yaml")
    n = lin.actuators[0]
    table = _with_map(_raw(), 0, [0.0, 1.0], [n.offset, n.gain + n.offset], "rev/s")
    mapped = parse_platform_config(table, "cfg.yaml")
    p_lin, p_map = load_platform(lin), load_platform(mapped)
    rng = np.random.default_rng(3)
    x = np.zeros(p_lin.n_x)
    L = p_lin.layout
    x[L.sx("pos")] = [0.81, 0.11, 500.0]
    x[L.sx("vel")] = [24.0, 1.0, 0.3]
    x[L.sx("quat")] = [1.0, 0.0, 0.03, 0.0]
    x[L.sx("act")] = [90.0, 0.01, -0.02, 0.0]
    x[L.sx("coef")] = [c.value for c in lin.coefficients]
    f_lin, f_map = np.zeros(p_lin.n_x), np.zeros(p_lin.n_x)
    for _ in range(5):
        u = np.array([rng.uniform(0.0, 1.0), *rng.uniform(-1.0, 1.0, 3)])
        p_lin.f(x, p_lin.model_commands(u), f_lin)
        p_map.f(x, p_map.model_commands(u), f_map)
        np.testing.assert_allclose(f_map, f_lin, rtol=1e-12, atol=1e-12)
    assert p_lin.model_commands(u) is u  # no table: the commands as they are
    t = np.arange(200, dtype=np.float64) * 0.01
    cmd = np.column_stack([0.2 + 0.6 * (t > 1.0), np.zeros((200, 3))])
    a_map, a_lin = simulate_actuators(t, t, cmd, mapped), simulate_actuators(t, t, cmd, lin)
    assert np.allclose(a_map, a_lin, rtol=1e-12, atol=1e-9)


def test_table_sets_the_actuator_equilibrium_of_the_dynamics() -> None:
    """With the table the propeller speed settles at the table's value of the command: the
    actuator rate of eq. (5) vanishes there and pulls toward it elsewhere."""
    cfg = _mapped_cfg()
    pl = load_platform(cfg)
    L = pl.layout
    x = np.zeros(pl.n_x)
    x[L.sx("pos")] = [0.81, 0.11, 500.0]
    x[L.sx("vel")] = [24.0, 0.0, 0.0]
    x[L.sx("quat")] = [1.0, 0.0, 0.0, 0.0]
    x[L.sx("coef")] = [c.value for c in cfg.coefficients]
    u = np.array([0.45, 0.0, 0.0, 0.0])
    out = np.zeros(pl.n_x)
    i = L.sx("act").start
    for a, sign in ((98.0, 0.0), (90.0, 1.0), (105.0, -1.0)):
        x[i] = a
        pl.f(x, pl.model_commands(u), out)
        assert np.sign(round(out[i], 9)) == sign
    x[i] = 90.0
    pl.f(x, pl.model_commands(u), out)
    assert out[i] == pytest.approx((98.0 - 90.0) / cfg.actuators[0].tau)
