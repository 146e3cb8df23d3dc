"""Platform configuration loading: typed objects, clear errors naming file and key."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from vdm_estimator.config import (
    CONFIG_DIR,
    ConfigError,
    load_platform_config,
    parse_platform_config,
)


def _raw(name: str) -> Any:
    return yaml.safe_load((CONFIG_DIR / f"{name}.yaml").read_text())


@pytest.mark.parametrize("name,n_coef,n_act", [("tp2", 21, 4), ("concordes", 14, 3)])
def test_shipped_configs_load(name: str, n_coef: int, n_act: int) -> None:
    cfg = load_platform_config(name)
    assert cfg.name == name
    assert len(cfg.coefficients) == n_coef
    assert len(cfg.actuators) == n_act
    assert cfg.filter.period_s == pytest.approx(0.01)
    assert np.all(np.linalg.eigvalsh(np.array(cfg.inertia)) > 0)


def _walk_leaves(node: Any, path: str, out: list[tuple[str, dict[str, Any]]]) -> None:
    if isinstance(node, dict) and "value" in node:
        out.append((path, node))
    elif isinstance(node, dict):
        for k, v in node.items():
            _walk_leaves(v, f"{path}.{k}", out)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            _walk_leaves(v, f"{path}[{i}]", out)


@pytest.mark.parametrize("name", ["tp2", "concordes"])
def test_every_leaf_has_unit_description_source(name: str) -> None:
    leaves: list[tuple[str, dict[str, Any]]] = []
    _walk_leaves(_raw(name), "", leaves)
    assert len(leaves) > 50
    for path, node in leaves:
        for k in ("unit", "description", "source"):
            assert k in node, f"{name}: {path} lacks {k}"


def test_missing_key_names_file_and_key() -> None:
    data = _raw("tp2")
    del data["airframe"]["mass"]
    with pytest.raises(ConfigError, match=r"cfg\.yaml: airframe\.mass: missing key"):
        parse_platform_config(data, "cfg.yaml")


def test_mistyped_value() -> None:
    data = _raw("tp2")
    data["filter"]["period_s"]["value"] = "fast"
    with pytest.raises(ConfigError, match=r"filter\.period_s: expected a number"):
        parse_platform_config(data, "cfg.yaml")


def test_out_of_range_value() -> None:
    data = _raw("tp2")
    data["atmosphere"]["rho"]["value"] = 7.0
    with pytest.raises(ConfigError, match=r"atmosphere\.rho: value 7.0 above maximum"):
        parse_platform_config(data, "cfg.yaml")


def test_bad_actuator_entry_is_located() -> None:
    data = _raw("tp2")
    del data["actuators"][2]["tau"]
    with pytest.raises(ConfigError, match=r"actuators\[2\]\.tau: missing key"):
        parse_platform_config(data, "cfg.yaml")


def test_negative_coefficient_sigma_rejected() -> None:
    data = _raw("concordes")
    data["coefficients"]["C_My_de"]["sigma"] = -1
    with pytest.raises(ConfigError, match=r"coefficients\.C_My_de: 'sigma'"):
        parse_platform_config(data, "cfg.yaml")


def test_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_platform_config(tmp_path / "nope.yaml")


def test_param_vector_by_name_and_overrides() -> None:
    cfg = load_platform_config("tp2")
    p = cfg.param_vector(["m", "Ixz", "gain_de", "r_bG_z", "C_My_de"], {"C_My_de": -1.5})
    assert p.tolist() == [11.0, 0.1204, 0.4363, -0.15, -1.5]
    assert cfg.inertia[0][2] == -0.1204  # tensor element = -product of inertia
    with pytest.raises(ConfigError, match="no value for parameter"):
        cfg.param_vector(["not_a_param"])
    cfg2 = cfg.with_coefficients({"C_Fz_alpha": -4.0})
    assert (
        dict(zip(cfg2.coefficient_names, cfg2.coefficient_values(), strict=True))["C_Fz_alpha"]
        == -4.0
    )


@pytest.mark.parametrize(
    "edit,match",
    [
        (lambda d: d["airframe"]["mass"].update(value=-11.0), r"airframe\.mass: must be > 0"),
        (lambda d: d["actuators"][1]["tau"].update(value=0.0), r"actuators\[1\]\.tau: must be > 0"),
        (lambda d: d["airframe"]["Ixx"].update(value=-0.5), "not positive definite"),
        (lambda d: d["filter"]["period_s"].update(value=0.0), r"filter\.period_s: must be > 0"),
    ],
)
def test_physical_limits_hold_without_yaml_bounds(edit: Any, match: str) -> None:
    """Physical limits are checked in code: a YAML without min/max cannot give a negative mass
    (before: ran, a 20-s outage 41.8 m instead of 17.1 m) or tau = 0 (ZeroDivisionError)."""
    data = _raw("tp2")
    _walk = [data]
    while _walk:  # drop every min/max of the file
        node = _walk.pop()
        if isinstance(node, dict):
            node.pop("min", None)
            node.pop("max", None)
            _walk.extend(node.values())
        elif isinstance(node, list):
            _walk.extend(node)
    parse_platform_config(data, "cfg.yaml")  # still valid as shipped
    edit(data)
    with pytest.raises(ConfigError, match=match):
        parse_platform_config(data, "cfg.yaml")


def test_atmosphere_model() -> None:
    """``atmosphere.model``: ``constant`` (the shipped configs, and when absent) keeps ``rho``
    whatever the height; ``isa`` follows the ISA; any other value is an error naming the key."""
    data = _raw("tp2")
    cfg = parse_platform_config(data, "cfg.yaml")
    assert cfg.atmosphere == "constant" and cfg.density(1000.0) == cfg.rho
    del data["atmosphere"]["model"]
    assert parse_platform_config(data, "cfg.yaml").atmosphere == "constant"
    data["atmosphere"]["model"] = "isa"
    isa = parse_platform_config(data, "cfg.yaml")
    assert isa.density(1000.0) == pytest.approx(1.1117, abs=2e-4)
    assert isa.density(None) == isa.rho
    data["atmosphere"]["model"] = "us76"
    with pytest.raises(ConfigError, match=r"atmosphere\.model: must be one of"):
        parse_platform_config(data, "cfg.yaml")
