"""``vdmnav identify`` on a simulated flight (the simulator's truth model is richer than the VDM).

Calibration flights are flown in calm air (docs/new-platform.md): the test flies the simulator's
90 s ``short`` mission with a steady wind and no turbulence, identifies through the CLI entry
point and compares with the simulator's mapping of its truth onto the VDM's terms
(``FlightInfo.extra["vdm_truth_coefficients"]``)."""

from __future__ import annotations

import argparse
import dataclasses
import re
from pathlib import Path

import pytest
import yaml

sim_runner = pytest.importorskip("vdm_estimator.sim.runner")
from vdm_estimator.config import CONFIG_DIR, load_platform_config  # noqa: E402
from vdm_estimator.identify import cli  # noqa: E402
from vdm_estimator.identify.api import identify, load_identification_config  # noqa: E402
from vdm_estimator.identify.flight import load_flight  # noqa: E402
from vdm_estimator.sim import scenarios  # noqa: E402
from vdm_estimator.sim.output import write_flight  # noqa: E402
from vdm_estimator.sim.wind import WindConfig  # noqa: E402

# Terms whose truth counterpart the VDM has and this mission excites (pitch, yaw, lift, thrust).
EXCITED = ("C_My_de", "C_My_wy", "C_My_alpha", "C_Mz_dr", "C_Mz_wz", "C_Mz_beta", "C_Fy1")
#: Excited but in the thrust/drag family that is nearly collinear on a 90 s flight (C_FT3 and
#: C_Fx1 both scale with V^2): its value must be right, the "halved the prior" test is marginal.
ACCURATE_ONLY = ("C_FT3",)


@pytest.fixture(scope="module")
def calm_flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = scenarios.SCENARIOS["short"]
    sc = dataclasses.replace(
        base,
        name="identify_calm",
        wind=WindConfig(mean_n=(4.0, -2.0, 0.0), variation=0.0, turbulence="none"),
    )
    scenarios.SCENARIOS[sc.name] = sc
    try:
        run = sim_runner.simulate(sc.name, sim_runner.SimSettings(seed=0))
    finally:
        del scenarios.SCENARIOS[sc.name]
    path = tmp_path_factory.mktemp("identify") / "calm.mcap"
    write_flight(run, path)
    return path


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["identify", *argv])
    return int(args.func(args))


def test_cli_identifies_from_giinav_by_default(
    calm_flight: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A real user's log has no reference trajectory: the default source is GiiNav even when
    the log has one, and the summary says which source was used."""
    out = tmp_path / "coefs.yaml"
    assert _cli([str(calm_flight), "--platform", "tp2", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("navigation source: giinav (GiiNav INS/GNSS")
    assert "reference trajectory is not used" in text
    assert "navigation source: giinav" in out.read_text().splitlines()[0]
    wind = re.search(r"wind segment 0 \[.*\] s: N (\S+)\+-\S+  E (\S+)\+-", text)
    assert wind is not None, text
    assert [float(wind[1]), float(wind[2])] == pytest.approx([4.0, -2.0], abs=0.3)
    force = next(ln.split() for ln in text.splitlines() if ln.startswith("force "))
    assert float(force[3]) > 0.99  # explained variance of the force equation
    raw = yaml.safe_load((CONFIG_DIR / "tp2.yaml").read_text())
    raw["coefficients"] = yaml.safe_load(out.read_text())["coefficients"]
    path = tmp_path / "identified.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    new = load_platform_config(path)  # the written section replaces the config's as is
    cfg = load_platform_config("tp2")
    assert new.coefficient_names == cfg.coefficient_names
    assert [c.sign for c in new.coefficients] == [c.sign for c in cfg.coefficients]


def test_cli_reference_source_only_when_asked(
    calm_flight: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # a 10 s window is refused after the source is chosen: no identification run needed
    assert _cli([str(calm_flight), "--platform", "tp2", "--nav-source", "reference",
                 "--window", "0:10"]) == 2  # fmt: skip
    cap = capsys.readouterr()
    assert cap.out.startswith("navigation source: reference (the log's reference trajectory")
    assert "not used" not in cap.out and "at least 30 s" in cap.err


def test_excited_coefficients_match_truth_mapping(calm_flight: Path) -> None:
    fi = load_flight(calm_flight, "reference")
    assert fi.truth, "simulator did not store vdm_truth_coefficients"
    res = identify(fi, load_identification_config("tp2"))
    assert res.fit.wind[0] == pytest.approx([4.0, -2.0, 0.0], abs=0.1)
    reps = {r.name: r for r in res.coefficients}
    for name in EXCITED + ACCURATE_ONLY:
        r = reps[name]
        assert r.determined or name in ACCURATE_ONLY, name
        assert abs(r.value - fi.truth[name]) < 4.0 * r.sigma, (
            name,
            r.value,
            r.sigma,
            fi.truth[name],
        )
    # The constant-drag / J^2-thrust pair is structurally collinear: flagged or loose, never tight.
    flagged = [r.name for r in res.coefficients if not r.determined]
    assert flagged, "a 90 s flight cannot determine every coefficient"


def test_flight_without_gnss_is_rejected(calm_flight: Path, tmp_path: Path) -> None:
    from shared import keys
    from shared.flightlog import FlightLogWriter, read_flight

    log = read_flight(calm_flight)
    path = tmp_path / "nognss.mcap"
    with FlightLogWriter(path, log.info) as w:
        for suffix, t, msg in log.messages():
            if suffix not in (keys.GNSS_POS, keys.GNSS_VEL):
                w.write(suffix, msg, t)
    from vdm_estimator.identify import IdentificationError

    with pytest.raises(IdentificationError, match="no GNSS"):
        load_flight(path)
