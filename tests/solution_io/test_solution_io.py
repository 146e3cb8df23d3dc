"""Solution writers: MCAP read back with the ``mcap`` reader, every message validated against
its channel's JSON Schema; CSV read back with the csv module; format chosen by suffix."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

from vdm_estimator.solution import Solution, SolutionError, load_solution
from vdm_estimator.solution_io import solution_path, write_solution

T0 = 1_400_000_000_000_000_000


def _solution(n: int = 50) -> Solution:
    rng = np.random.default_rng(3)
    t = T0 + np.arange(n, dtype=np.int64) * 10_000_000
    lla = np.column_stack(
        [
            np.radians(47.0) + 1e-6 * np.arange(n),
            np.radians(8.0) + 2e-6 * np.arange(n),
            500.0 + np.arange(n),
        ]
    )
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    sigma = np.abs(rng.normal(size=(n, 9)))
    sigma[3, 0] = np.nan
    coef_sigma = np.abs(rng.normal(size=(n, 2)))
    coef_sigma[20:] = np.nan  # frozen after a state reduction
    sol = Solution(
        {
            "flight": "f.mcap",
            "t0_ns": T0,
            "coef_names": ["C_Fx1", "C_My_de"],
            "outages": [[1.0, 2.0]],
        }
    )
    sol.add(
        "vdm",
        t_ns=t,
        lla=lla,
        v_n=rng.normal(size=(n, 3)),
        q_nb=q,
        sigma=sigma,
        n_state=np.full(n, 47),
        wind_n=rng.normal(size=(n, 3)),
        wind_sigma=np.abs(rng.normal(size=(n, 3))),
        coef=rng.normal(size=(n, 2)),
        coef_sigma=coef_sigma,
        mode=np.array(["full"] * (n // 2) + ["reduced"] * (n - n // 2)),  # a field added later
        innov_gnss=rng.normal(size=(n, 2, 3)),
    )
    sol.add("giinav", t_ns=t[: n // 2], lla=lla[: n // 2])
    return sol


def test_mcap_is_readable_and_schemas_validate(tmp_path: Path) -> None:
    sol = _solution()
    p = tmp_path / "sol.mcap"
    write_solution(sol, p)
    counts: dict[str, int] = {}
    first: dict[str, dict] = {}
    with p.open("rb") as fh:
        reader = make_reader(fh)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        for schema, channel, message in reader.iter_messages():
            assert schema is not None and schema.encoding == "jsonschema"
            assert channel.message_encoding == "json"
            obj = json.loads(message.data)  # strict JSON: no NaN tokens
            jsonschema.validate(obj, json.loads(schema.data))
            ts = obj["timestamp"]
            assert ts["sec"] * 10**9 + ts["nsec"] == message.log_time
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            first.setdefault(channel.topic, obj)
            if channel.topic == "/vdm/position" and message.log_time == T0 + 3 * 10_000_000:
                assert obj["position_covariance_type"] == 0  # NaN sigma
    assert json.loads(meta["vdmnav.solution"]["json"])["coef_names"] == ["C_Fx1", "C_My_de"]
    expected = {
        "/vdm/position", "/vdm/attitude", "/vdm/velocity", "/vdm/wind", "/vdm/coefficients",
        "/vdm/coefficient_sigma", "/vdm/sigma", "/vdm/n_state", "/vdm/mode", "/vdm/innov_gnss",
        "/giinav/position",
    }  # fmt: skip
    assert set(counts) == expected
    assert counts["/vdm/position"] == 50 and counts["/giinav/position"] == 25
    a = sol.methods["vdm"]
    pos = first["/vdm/position"]
    assert pos["latitude"] == pytest.approx(47.0) and pos["altitude"] == pytest.approx(500.0)
    assert pos["position_covariance"][0] == pytest.approx(a["sigma"][0, 1] ** 2)  # east first
    o = first["/vdm/attitude"]["pose"]["orientation"]
    assert [o["w"], o["x"], o["y"], o["z"]] == pytest.approx(a["q_nb"][0].tolist())
    assert first["/vdm/coefficients"]["C_My_de"] == pytest.approx(a["coef"][0, 1])
    assert first["/vdm/mode"]["value"] == "full"
    assert len(first["/vdm/innov_gnss"]["value"]) == 6


def test_mcap_schema_rejects_a_wrong_message(tmp_path: Path) -> None:
    """The schemas are not vacuous: a LocationFix without latitude fails them."""
    p = tmp_path / "sol.mcap"
    write_solution(_solution(), p)
    with p.open("rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages(topics=["/vdm/position"]):
            obj = json.loads(message.data)
            del obj["latitude"]
            with pytest.raises(jsonschema.ValidationError, match="latitude"):
                jsonschema.validate(obj, json.loads(schema.data))
            assert schema.name == "foxglove.LocationFix" and channel.topic == "/vdm/position"
            break


def test_csv_is_a_real_table(tmp_path: Path) -> None:
    sol = _solution()
    p = tmp_path / "sol.csv"
    write_solution(sol, p)
    assert not p.read_bytes().startswith(b"PK")  # not a zip archive
    with p.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 75
    vdm = [r for r in rows if r["method"] == "vdm"]
    gii = [r for r in rows if r["method"] == "giinav"]
    a = sol.methods["vdm"]
    assert float(vdm[2]["lat_deg"]) == pytest.approx(np.degrees(a["lla"][2, 0]), abs=1e-12)
    assert float(vdm[4]["t_s"]) == pytest.approx(0.04)
    assert float(vdm[1]["coef.C_Fx1"]) == a["coef"][1, 0]
    assert vdm[30]["coef_sigma.C_My_de"] == "nan" and vdm[7]["mode"] == "full"
    assert float(vdm[0]["innov_gnss.5"]) == a["innov_gnss"][0, 1, 2]
    assert float(vdm[0]["q2"]) == a["q_nb"][0, 2]
    assert gii[0]["v_n"] == "" and int(gii[0]["t_ns"]) == T0
    meta = json.loads((tmp_path / "sol.meta.json").read_text())
    assert meta["methods"] == ["giinav", "vdm"]


def test_npz_still_round_trips_and_bad_suffix_is_refused(tmp_path: Path) -> None:
    sol = _solution()
    write_solution(sol, tmp_path / "sol.npz")
    back = load_solution(tmp_path / "sol.npz")
    assert np.array_equal(back.methods["vdm"]["lla"], sol.methods["vdm"]["lla"])
    with pytest.raises(SolutionError, match="unknown solution format"):
        write_solution(sol, tmp_path / "sol.txt")
    with pytest.raises(argparse.ArgumentTypeError, match=r"\.txt"):
        solution_path("out/sol.txt")
    assert solution_path("a/b.MCAP") == Path("a/b.MCAP")
