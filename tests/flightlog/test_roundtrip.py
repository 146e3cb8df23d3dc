"""Flight-log round trips: every message type, order, arrays, metadata, codec equivalence."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from flightlog.samples import T0, samples
from shared import flightlog_codec as codec
from shared import keys
from shared import messages as m
from shared.flightlog import FlightInfo, FlightLogError, FlightLogWriter, read_flight

INFO = FlightInfo(
    "rtf14", "tp2", T0, 1680.0, ((540.0, 300.0), (1080.0, 300.0)), seed=7, extra={"note": "test"}
)


def _eq(a: m.Message, b: m.Message) -> bool:
    if type(a) is not type(b):
        return False
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            if not np.array_equal(x, y):
                return False
        elif f.name == "metrics":
            if x.keys() != y.keys() or not all(
                (np.isnan(x[k]) and np.isnan(y[k])) or x[k] == y[k] for k in x
            ):
                return False
        elif x != y:
            return False
    return True


def test_samples_cover_every_kind() -> None:
    assert {msg.KIND for _, msg in samples()} == set(m.MESSAGE_TYPES)


def test_every_type_round_trips_through_a_file(tmp_path: Path) -> None:
    # Given one message of each kind, written twice 10 ms apart
    path = tmp_path / "f.mcap"
    with FlightLogWriter(path, INFO) as w:
        for k in range(2):
            for suffix, msg in samples(T0 + k * 10_000_000):
                w.write(suffix, msg, log_time_ns=T0 + k * 10_000_000 + 5)
    # When read back
    log = read_flight(path)
    # Then info, streams and every message are identical
    assert log.errors == []
    assert log.complete
    assert log.info == INFO
    assert log.vehicle == keys.DEFAULT_VEHICLE
    assert set(log.suffixes()) == {s for s, _ in samples()}
    for suffix, msg in samples():
        got = log.stream(suffix)
        assert len(got) == 2
        assert _eq(got[0], msg), suffix
        assert log.kind(suffix) == msg.KIND


def test_arrays_columns(tmp_path: Path) -> None:
    path = tmp_path / "f.mcap"
    with FlightLogWriter(path, INFO) as w:
        for i in range(5):
            for suffix, msg in samples(T0 + i * 1000):
                w.write(suffix, msg, log_time_ns=T0 + i * 1000 + 7)
    log = read_flight(path)
    imu = log.arrays(keys.IMU)
    assert imu["t_ns"].dtype == np.int64 and imu["t_ns"].tolist() == [
        T0 + i * 1000 for i in range(5)
    ]
    assert imu["log_time_ns"].tolist() == [T0 + i * 1000 + 7 for i in range(5)]
    assert imu["f_b"].shape == (5, 3) and imu["f_b"][0].tolist() == [0.1, -0.2, -9.81]
    assert imu["dt_s"].shape == (5,)
    cc = log.arrays(keys.CC)
    assert cc["u"].shape == (5, 4)
    nav = log.arrays(keys.NAV_VDM)
    assert nav["mode"].tolist() == ["vdm"] * 5 and nav["n_state"].tolist() == [42] * 5
    mat = log.arrays("cov")
    assert mat["value"].shape == (5, 3, 3)
    with pytest.raises(ValueError):
        imu["f_b"][0, 0] = 1.0  # read-only
    with pytest.raises(KeyError, match="no stream"):
        log.arrays("sensor/nothing")


def test_out_of_order_writes_come_back_in_log_time_order(tmp_path: Path) -> None:
    # Given GNSS written with shuffled arrival times, interleaved with IMU written backwards
    rng = np.random.default_rng(1)
    path = tmp_path / "f.mcap"
    n = 3000
    arrivals = rng.permutation(n) * 1_000_000 + T0
    with FlightLogWriter(path, INFO, chunk_size=4096) as w:
        for i in range(n):
            msg = m.GnssPos(T0 + i, "g", (0.1, 0.2, float(i)), (1.0, 1.0, 1.0))
            w.write(keys.GNSS_POS, msg, log_time_ns=int(arrivals[i]))
            w.write(
                keys.IMU,
                m.ImuSample(
                    T0 + (n - i) * 1_000_000, "i", (0.0, 0.0, float(i)), (0.0, 0.0, 0.0), 0.01
                ),
            )
        # equal log times keep write order
        for j in range(3):
            w.write(keys.BARO, m.Baro(T0 + 5, "b", float(j), 1.0), log_time_ns=T0 + 5)
    log = read_flight(path)
    assert log.errors == []
    t = log.log_times(keys.GNSS_POS)
    assert np.all(np.diff(t) > 0)
    h = [msg.lla[2] for msg in log.stream(keys.GNSS_POS)]
    assert h == [float(i) for i in np.argsort(arrivals)]
    assert log.arrays(keys.GNSS_POS)["lla"][:, 2].tolist() == h
    assert [msg.h_m for msg in log.stream(keys.BARO)] == [0.0, 1.0, 2.0]
    merged = list(log.messages())
    times = [lt for _, lt, _ in merged]
    assert times == sorted(times) and len(merged) == 2 * n + 3
    only = list(log.messages([keys.BARO, "absent"]))
    assert [s for s, _, _ in only] == [keys.BARO] * 3


def test_flushed_chunks_carry_chunk_indexes_but_no_message_indexes(tmp_path: Path) -> None:
    # Given a log written as the recorder writes it: many small flushed chunks, three channels
    path = tmp_path / "f.mcap"
    with FlightLogWriter(path, INFO) as w:
        for k in range(40):
            for i in range(25):
                t = T0 + (25 * k + i) * 10_000_000
                w.write(keys.IMU, m.ImuSample(t, "i", (0.0, 0.0, -9.8), (0.0, 0.0, 0.0), 0.01))
                w.write(keys.BARO, m.Baro(t, "b", float(i), 1.0))
            w.write(keys.GNSS_POS, m.GnssPos(t, "g", (0.1, 0.2, 3.0), (1.0, 1.0, 1.0)))
            w.flush()
    # Then the summary indexes every chunk, no message index records were written (their
    # entries, one per channel per chunk, were the writer's memory growth), and both the mcap
    # library's seeking reader and ours read every message in log-time order
    with path.open("rb") as fh:
        summary = make_reader(fh).get_summary()
        assert summary is not None and len(summary.chunk_indexes) == 40
        assert all(ci.message_index_offsets == {} for ci in summary.chunk_indexes)
        fh.seek(0)
        times = [msg.log_time for _, _, msg in make_reader(fh).iter_messages(log_time_order=True)]
    assert len(times) == 40 * 51 and times == sorted(times)
    with path.open("rb") as fh:
        kinds = {type(r).__name__ for r in StreamReader(fh).records}
    assert "MessageIndex" not in kinds and "ChunkIndex" in kinds
    assert len(list(read_flight(path).messages())) == 40 * 51


def test_codec_matches_reference() -> None:
    for _, msg in samples():
        payload = codec.encode(msg)
        assert payload == m.encode(msg)
        assert _eq(codec.decode(payload), m.decode(payload))


@pytest.mark.parametrize(
    "body",
    [
        {
            "k": "imu",
            "v": 1,
            "t_ns": 1,
            "source": "s",
            "f_b": [0.0, 0.0],
            "omega_b": [0.0] * 3,
            "dt_s": 0.1,
        },
        {
            "k": "imu",
            "v": 1,
            "t_ns": 1,
            "source": "s",
            "f_b": [0.0, 0.0, float("nan")],
            "omega_b": [0.0] * 3,
            "dt_s": 0.1,
        },
        {"k": "imu", "v": 2, "t_ns": 1, "source": "s"},
        {"k": "baro", "v": 1, "t_ns": True, "source": "s", "h_m": 1.0, "sigma_m": 1.0},
        {"k": "baro", "v": 1, "t_ns": 1, "source": "s", "h_m": 1.0},
        {"k": "nope", "v": 1},
    ],
)
def test_codec_rejects_like_reference(body: dict[str, object]) -> None:
    import msgpack

    payload = msgpack.packb(body)
    with pytest.raises(m.MessageError) as ref:
        m.decode(payload)
    with pytest.raises(m.MessageError) as fast:
        codec.decode(payload)
    assert str(fast.value) == str(ref.value)


def test_codec_accepts_ints_for_floats_like_reference() -> None:
    import msgpack

    payload = msgpack.packb(
        {"k": "baro", "v": 1, "t_ns": 5, "source": "s", "h_m": 3, "sigma_m": 1.0}
    )
    assert codec.decode(payload) == m.decode(payload)


def test_writer_rejects_bad_input(tmp_path: Path) -> None:
    with FlightLogWriter(tmp_path / "f.mcap", INFO) as w:
        with pytest.raises(ValueError, match="log_time_ns"):
            w.write(keys.CC_RAW, m.ControlCommandRaw(0, "ap", 5, (0.0,)))
        with pytest.raises(ValueError, match="unknown message kind"):
            w.write_payload(keys.IMU, "bogus", b"", T0, T0)
    with pytest.raises(FlightLogError, match="after close"):
        w.write(keys.BARO, m.Baro(T0, "b", 1.0, 1.0))
    with pytest.raises(FlightLogError, match="cannot create"):
        FlightLogWriter(tmp_path / "missing" / "f.mcap", INFO)


def test_mixed_kinds_and_bad_payloads(tmp_path: Path) -> None:
    path = tmp_path / "f.mcap"
    with FlightLogWriter(path, INFO, vehicle="uav7") as w:
        w.write(keys.STATUS, m.Status(T0, "a", {"n": 1}, {}))
        w.write(keys.STATUS, m.Baro(T0 + 1, "b", 1.0, 1.0))
        w.write_payload(keys.IMU, "imu", b"\xc1garbage", T0 + 2, T0 + 2)
        w.write(keys.IMU, m.ImuSample(T0 + 3, "i", (0.0,) * 3, (0.0,) * 3, 0.01))
    log = read_flight(path)
    assert log.vehicle == "uav7" and log.vehicles == ["uav7"]
    assert [type(x).__name__ for x in log.stream(keys.STATUS)] == ["Status", "Baro"]
    with pytest.raises(FlightLogError, match="mixes message kinds"):
        log.arrays(keys.STATUS)
    assert len(log.stream(keys.IMU)) == 1
    assert len(log.errors) == 1 and "vdmnav/uav7/sensor/imu" in log.errors[0]
    assert "undecodable" in log.errors[0]
