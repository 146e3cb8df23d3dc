"""`vdmnav evaluate` on a flight without truth: the GNSS fixes are the reference (issue 16 s4).

One short simulated flight (55 s, the VDM filter from its hand-over at ~24 s, a 20-s outage at
30 s), navigated once; copies of its log without ``reference/truth`` stand in for a real flight:
an imported one (every fix on ``sensor/gnss/pos``) and a recorded one (the withheld fixes only on
``reference/gnss/pos``).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from shared import keys
from shared.flightlog import FlightLogWriter, read_flight
from shared.messages import Message
from vdm_estimator import cli
from vdm_estimator.outages import in_outage, outage_windows_ns
from vdm_estimator.sim.output import write_flight
from vdm_estimator.sim.runner import SimSettings, simulate

OUTAGE = (30.0, 20.0)


def _copy(src: Path, dst: Path, keep: Callable[[str, Message], str | None]) -> Path:
    """``src`` rewritten to ``dst``, each message on the stream ``keep`` returns (None: dropped)."""
    log = read_flight(src)
    with FlightLogWriter(dst, log.info, vehicle=log.vehicle) as w:
        for suffix, t, msg in log.messages():
            to = keep(suffix, msg)
            if to is not None:
                w.write(to, msg, t)
    return dst


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("gnssref")
    truth = tmp / "sim.mcap"
    write_flight(simulate("short", SimSettings(seed=3, duration_s=55.0)), truth)
    sol = tmp / "sol.npz"
    span = f"{OUTAGE[0]:g}:{OUTAGE[1]:g}"
    argv = ["navigate", str(truth), "--config", "tp2", "--outage", span, "--methods", "vdm,ins"]
    assert cli.main([*argv, "-o", str(sol)]) == 0
    windows = outage_windows_ns(read_flight(truth).info.t0_ns, [OUTAGE])
    no_truth = _copy(truth, tmp / "imported.mcap",
                     lambda s, m: None if s == keys.REFERENCE_TRUTH else s)  # fmt: skip

    def recorded(s: str, m: Message) -> str | None:
        # as the ingest service records: every fix on reference/gnss/pos, none of the withheld
        # ones on sensor/gnss/pos; the copy on reference/gnss/pos is written below
        if s == keys.REFERENCE_TRUTH or (s == keys.GNSS_POS and in_outage(m.t_ns, windows)):
            return None
        return s

    rec = _copy(truth, tmp / "recorded_nav.mcap", recorded)
    log, nav = read_flight(truth), read_flight(rec)
    recorded_full = tmp / "recorded.mcap"
    with FlightLogWriter(recorded_full, log.info, vehicle=log.vehicle) as w:
        for suffix, t, msg in nav.messages():
            w.write(suffix, msg, t)
        for msg, t in zip(log.stream(keys.GNSS_POS), log.log_times(keys.GNSS_POS), strict=True):
            w.write(keys.REFERENCE_GNSS_POS, msg, int(t))
    return {"sol": sol, "truth": truth, "imported": no_truth, "recorded_nav": rec,
            "recorded": recorded_full}  # fmt: skip


def _evaluate(
    flight: dict[str, Path], which: str, capsys: pytest.CaptureFixture[str], *extra: str
) -> tuple[int, str, dict[str, Any] | None]:
    out = flight["sol"].parent / f"{which}{'_'.join(extra)}.json"
    rc = cli.main(["evaluate", str(flight["sol"]), "--reference", str(flight[which]),
                   "--json", str(out), *extra])  # fmt: skip
    text = capsys.readouterr().out
    return rc, text, json.loads(out.read_text()) if rc == 0 else None


def test_a_flight_without_truth_is_evaluated_against_its_gnss_fixes(
    flight: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    # Given the same solution evaluated against the truth and against the GNSS fixes alone
    rc_t, text_t, res_t = _evaluate(flight, "truth", capsys)
    rc_g, text_g, res_g = _evaluate(flight, "imported", capsys)
    assert rc_t == 0 and rc_g == 0 and res_t is not None and res_g is not None
    print(text_t, text_g, sep="\n")
    # Then the header names the reference
    assert "reference: truth (`reference/truth`)" in text_t
    assert "reference: GNSS fixes (`sensor/gnss/pos`; no truth in the log; inside outages the " \
        "held-back fixes)" in text_g  # fmt: skip
    assert res_g["reference"]["kind"] == "gnss" and res_t["reference"]["kind"] == "truth"
    # And the rows that need truth are left out with the reason, never printed as numbers
    m_t, m_g = res_t["outages"][0]["methods"], res_g["outages"][0]["methods"]
    assert {"wind_floor", "wind_hold"} <= set(m_t) and "omitted" not in res_t
    assert not {"wind_floor", "wind_hold"} & set(m_g)
    assert "| wind floor |" not in text_g and "| held-wind oracle |" not in text_g
    assert "wind floor, held-wind oracle: need the simulator's truth (true wind and air data); " \
        "not in this log" in text_g  # fmt: skip
    assert set(res_g["omitted"]) == {"wind_floor", "wind_hold", "nees_vel_h"}
    assert m_g["vdm"]["nees_vel_h"] is None
    # And the VDM outage error against the fixes (noise ~1.5 m) is within a few metres of truth
    for k in ("rms_h_m", "max_h_m", "rms_v_m"):
        assert m_g["vdm"][k] == pytest.approx(m_t["vdm"][k], abs=3.0), k
    assert m_g["vdm"]["rms_h_m"] > 1.0  # a real error, not a comparison with itself


def test_the_held_back_fixes_of_a_recorded_flight_and_the_reference_choice(
    flight: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    # Given a recorded flight: the fixes withheld during the outage only on reference/gnss/pos
    rc, text, res = _evaluate(flight, "recorded", capsys)
    assert rc == 0 and res is not None
    assert res["reference"]["stream"] == keys.REFERENCE_GNSS_POS
    _, _, imported = _evaluate(flight, "imported", capsys)
    assert imported is not None
    # Then it measures the same as the imported flight with every fix on sensor/gnss/pos
    assert res["outages"] == imported["outages"]
    # But without the held-back fixes there is nothing inside the outage: a clear error
    rc, text, _ = _evaluate(flight, "recorded_nav", capsys)
    assert rc == 1 and "outage 30 s + 20 s: no reference sample (sensor/gnss/pos) inside it" in text
    # And --against gnss on a simulated flight ignores its truth; --against truth needs one
    rc, text, res = _evaluate(flight, "truth", capsys, "--against", "gnss")
    assert rc == 0 and res is not None and res["reference"]["stream"] == keys.GNSS_POS
    assert res["outages"] == imported["outages"]
    rc, text, _ = _evaluate(flight, "imported", capsys, "--against", "truth")
    assert rc == 1 and "no truth (reference/truth) stream in the log" in text
