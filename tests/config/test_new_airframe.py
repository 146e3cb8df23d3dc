"""A new airframe by configuration alone (issue 14, section 2): any name, strict keys and units,
the kind's generated model, generic priors, one sigma rule, disabled sensors unused."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from vdm_estimator.cli import main
from vdm_estimator.config import (
    CONFIG_DIR,
    ConfigError,
    load_platform_config,
    parse_platform_config,
)
from vdm_estimator.config_model import check_model, model_names
from vdm_estimator.core.health import HealthLimits
from vdm_estimator.importers.csv import PLATFORM_ACTUATORS
from vdm_estimator.navigate_methods import coef_column_names
from vdm_estimator.platforms import load_platform
from vdm_estimator.sensor_sigma import GnssSigmas, sigma_or
from vdm_estimator.tuning import HEALTH_UNITS


def _raw(name: str = "tp2") -> Any:
    return yaml.safe_load((CONFIG_DIR / f"{name}.yaml").read_text())


def _write(tmp_path: Path, data: Any, name: str = "t28.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


@pytest.mark.parametrize("kind", ["conventional", "tp2"])
def test_any_name_uses_its_kinds_generated_model(tmp_path: Path, kind: str) -> None:
    data = _raw()
    data["platform"] = {"name": "t28", "kind": kind}
    cfg = check_model(load_platform_config(_write(tmp_path, data)))
    assert (cfg.name, cfg.kind, cfg.model) == ("t28", "conventional", "tp2")
    full, reduced = load_platform(cfg), load_platform(cfg, reduced=True)
    assert type(full).name == "tp2" and full.n_x > reduced.n_x  # both layouts of tp2
    assert coef_column_names(cfg.model) == list(model_names("tp2")[0])
    assert main(["config-check", str(tmp_path / "t28.yaml")]) == 0


def test_shipped_names_default_their_kind_and_c172p_has_its_own_name() -> None:
    data = _raw("concordes")
    del data["platform"]["kind"]
    assert parse_platform_config(data, "c.yaml").kind == "delta"
    data = _raw()
    data["platform"] = {"name": "t28"}
    with pytest.raises(ConfigError, match=r"platform\.kind: missing key"):
        parse_platform_config(data, "c.yaml")
    c172 = check_model(load_platform_config(CONFIG_DIR / "jsbsim_c172p.yaml"))
    assert (c172.name, c172.model) == ("c172p", "tp2")


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["filter"]["wind_model"].update(horizontal_sigmaa=d["filter"]["wind_model"]
                                                     .pop("horizontal_sigma")),
         r"filter\.wind_model\.horizontal_sigmaa: unknown key"),
        (lambda d: d["filter"].update(helth={}), r"filter\.helth: unknown key"),
        (lambda d: d["airframe"]["S"].update(unit="ft^2"), r"airframe\.S: unit 'ft\^2'"),
        (lambda d: d["filter"]["wind_model"]["coast_sigma"].update(unit="m/s"),
         r"filter\.wind_model\.coast_sigma: unit"),
        (lambda d: d["actuators"][1].update(trim=0.0), r"actuators\[1\]\.trim: unknown key"),
        (lambda d: d["airframe"]["mass"].update(vaule=3.0), r"airframe\.mass: unknown field"),
        (lambda d: d["coefficients"]["C_My_de"].update(sgn=-1), r"C_My_de: unknown field"),
        (lambda d: d["platform"].update(kind="biplane"), r"platform\.kind: must be one of"),
    ],
)  # fmt: skip
def test_unknown_keys_and_units_name_the_key(edit: Any, match: str) -> None:
    data = _raw()
    edit(data)
    with pytest.raises(ConfigError, match=match):
        parse_platform_config(data, "cfg.yaml")


def test_tuning_is_read_by_the_one_loader() -> None:
    data = _raw()
    data["filter"]["wind_model"]["horizontal_sigma"]["value"] = 1.7
    data["filter"]["coefficient_model"]["tau_s"]["value"] = 123.0
    data["filter"]["health"] = {
        "every": {"value": 3, "unit": "-", "description": "d"},
        "alpha_max": {"value": 0.4, "unit": "rad", "description": "d"},
    }
    t = parse_platform_config(data, "cfg.yaml").tuning
    assert t.wind.horizontal_sigma == 1.7 and t.coef.tau_s == 123.0
    assert t.health.every == 3 and t.health.alpha_max == 0.4
    assert {f.name for f in dataclasses.fields(HealthLimits)} == set(HEALTH_UNITS)
    data["filter"]["recovery"]["after_s"]["value"] = "soon"
    with pytest.raises(ConfigError, match=r"filter\.recovery\.after_s: expected a number"):
        parse_platform_config(data, "cfg.yaml")


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["coefficients"].update(C_Xyz={**d["coefficients"]["C_My1"]}),
         r"\['C_Xyz'\] are not coefficients"),
        (lambda d: d["coefficients"].pop("C_My_de"), r"missing \['C_My_de'\]"),
        (lambda d: d["actuators"].pop(), r"actuators: 3 given, .* has 4"),
        (lambda d: d["actuators"][2].update(command="elevon_left"),
         r"actuators\[2\]\.command: 'elevon_left'"),
    ],
)  # fmt: skip
def test_config_check_catches_what_navigate_would_fail_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], edit: Any, match: str
) -> None:
    data = _raw()
    data["platform"] = {"name": "t28", "kind": "conventional"}
    edit(data)
    p = _write(tmp_path, data)
    assert main(["config-check", str(p)]) == 1
    err = capsys.readouterr().err
    assert "t28.yaml" in err
    assert __import__("re").search(match, err), err
    with pytest.raises(ConfigError, match=match):
        load_platform(load_platform_config(p))


def test_config_without_coefficients_uses_the_kinds_generic_priors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = _raw("concordes")
    data["platform"] = {"name": "mywing", "kind": "delta"}
    del data["coefficients"]
    p = _write(tmp_path, data, "mywing.yaml")
    cfg = load_platform_config(p)
    ref = load_platform_config("concordes")
    assert cfg.coefficients_source == "generic" and cfg.coefficients == ref.coefficients
    assert main(["config-check", str(p)]) == 0
    assert "generic delta priors" in capsys.readouterr().out


def test_importer_commands_are_the_generated_models() -> None:
    for model, cmds in PLATFORM_ACTUATORS.items():
        assert cmds == model_names(model)[2]


def test_sigma_rule_message_else_config() -> None:
    cfg = load_platform_config("tp2")
    s = GnssSigmas(cfg)
    assert s.position((0.0, 0.0, 0.0)).tolist() == [1.5, 1.5, 3.0]
    assert s.position((0.7, 0.8, 0.9)).tolist() == [0.7, 0.8, 0.9]
    assert s.velocity((0.0, 0.0, 0.0)).tolist() == [0.05, 0.05, 0.1]
    assert sigma_or(0.0, np.array([0.5])).tolist() == [0.5]
