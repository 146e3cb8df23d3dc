"""Bad input gives a clear IdentificationError naming what is wrong."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import config, flight
from id_synth import make_flight

from vdm_estimator.config import CONFIG_DIR, load_platform_config
from vdm_estimator.identify import IdentificationError, identify, load_identification_config
from vdm_estimator.identify.cli import parse_window


def test_no_gnss() -> None:
    fi = dataclasses.replace(flight("tp2"), gnss_t=np.zeros(0))
    with pytest.raises(IdentificationError, match="GNSS"):
        identify(fi, config("tp2"))


def test_too_short() -> None:
    with pytest.raises(IdentificationError, match="at least 30 s"):
        identify(flight("tp2"), config("tp2"), window=(10.0, 25.0))


def test_no_manoeuvres() -> None:
    fi = make_flight(config("concordes"), 40.0, excite=0.0, noise_w=0.0005)
    with pytest.raises(IdentificationError, match="no manoeuvres"):
        identify(fi, config("concordes"))


def test_wrong_command_channels() -> None:
    fi = flight("concordes")
    with pytest.raises(IdentificationError, match="channels"):
        identify(fi, config("tp2"))


def _write_cfg(tmp_path: Path, drop: str | None, section: str = "airframe") -> Path:
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    if drop is not None:
        del raw[section][drop]
    p = tmp_path / "new.yaml"
    p.write_text(yaml.safe_dump(raw))
    return p


def test_config_lacking_geometry(tmp_path: Path) -> None:
    with pytest.raises(IdentificationError, match=r"lacks geometry.*airframe\.S"):
        load_identification_config(_write_cfg(tmp_path, "S"))


def test_new_platform_without_coefficients(tmp_path: Path) -> None:
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    del raw["coefficients"]
    p = tmp_path / "new.yaml"
    p.write_text(yaml.safe_dump(raw))
    cfg = load_identification_config(p)
    res = identify(flight("tp2"), cfg)
    assert "a priori" not in res.yaml_text  # nothing to fall back on: all from the flight
    vals = res.fit.values()
    assert vals["C_My_de"] == pytest.approx(flight("tp2").truth["C_My_de"], rel=0.02)
    # the section, with the kind's sign constraints, completes the config as is
    table = yaml.safe_load(res.yaml_text)["coefficients"]
    signs = {c.name: c.sign for c in config("tp2").coefficients}
    assert {n: e.get("sign", 0) for n, e in table.items()} == signs
    raw["coefficients"] = table
    p.write_text(yaml.safe_dump(raw))
    back = load_platform_config(p)
    assert back.coefficients_source == "config"
    assert {c.name: c.sign for c in back.coefficients} == signs


@pytest.mark.parametrize("text", ["5", "a:b", "10:5"])
def test_bad_window(text: str) -> None:
    with pytest.raises(IdentificationError, match="--window"):
        parse_window(text)


def test_window_parsing() -> None:
    assert parse_window("10:") == (10.0, float("inf"))
    assert parse_window(None) is None


def test_reference_air_data_without_reference_wind() -> None:
    fi = dataclasses.replace(flight("tp2"), wind_ref=None)
    with pytest.raises(IdentificationError, match="no reference wind"):
        identify(fi, config("tp2"), air="reference")
