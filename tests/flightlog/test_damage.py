"""Truncated and corrupted flight logs: partial data plus ``.errors``, or a clear error."""

from __future__ import annotations

from pathlib import Path

import pytest

from flightlog.samples import T0
from shared import keys
from shared import messages as m
from shared.flightlog import FlightInfo, FlightLogError, FlightLogWriter, read_flight

INFO = FlightInfo("short", "tp2", T0, 20.0, ())
N = 2000


def _write(path: Path) -> list[m.ImuSample]:
    msgs = [
        m.ImuSample(T0 + i * 10_000_000, "i", (0.0, 0.0, float(i)), (0.0,) * 3, 0.01)
        for i in range(N)
    ]
    with FlightLogWriter(path, INFO, chunk_size=8192) as w:  # many small chunks
        for x in msgs:
            w.write(keys.IMU, x)
    return msgs


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> tuple[bytes, list[m.ImuSample]]:
    path = tmp_path_factory.mktemp("d") / "good.mcap"
    msgs = _write(path)
    return path.read_bytes(), msgs


@pytest.mark.parametrize("frac", [0.0, 0.001, 0.01, 0.2, 0.5, 0.77, 0.95, 0.999])
def test_truncated_file_keeps_the_prefix(
    tmp_path: Path, good: tuple[bytes, list[m.ImuSample]], frac: float
) -> None:
    data, msgs = good
    cut = int(len(data) * frac)
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[:cut])
    try:
        log = read_flight(path)
    except FlightLogError as exc:
        # Only a file with nothing readable may raise, and the text names the file
        assert str(path) in str(exc)
        assert cut < 200
        return
    got = log.stream(keys.IMU) if keys.IMU in log.suffixes() else []
    assert got == msgs[: len(got)]  # a prefix, nothing invented
    if log.complete:  # cut inside the summary section: no data lost
        assert got == msgs
        return
    assert log.errors and all(str(path) in e for e in log.errors)
    if frac >= 0.5:
        assert len(got) >= N * frac * 0.8  # little lost besides the cut chunk
    assert log.info == INFO


def test_cut_after_data_section_reads_everything(
    tmp_path: Path, good: tuple[bytes, list[m.ImuSample]]
) -> None:
    data, msgs = good
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[:-30])  # footer and magic lost, data end intact
    log = read_flight(path)
    assert log.stream(keys.IMU) == msgs


@pytest.mark.parametrize("where", [0.3, 0.6])
@pytest.mark.parametrize("size", [1, 64, 3000])
def test_corrupted_region_is_skipped(
    tmp_path: Path, good: tuple[bytes, list[m.ImuSample]], where: float, size: int
) -> None:
    data, msgs = good
    a = int(len(data) * where)
    bad = bytearray(data)
    bad[a : a + size] = bytes((b ^ 0x5A) for b in bad[a : a + size])
    path = tmp_path / "bad.mcap"
    path.write_bytes(bytes(bad))
    log = read_flight(path)
    got = log.stream(keys.IMU)
    if size >= 3000:
        assert log.errors
    if not log.errors:  # the damage hit an index record the reader does not need
        assert got == msgs
    assert all(str(path) in e for e in log.errors)
    originals = {x.t_ns: x for x in msgs}
    assert all(originals[x.t_ns] == x for x in got)  # nothing invented
    # data before and after the damage both survive
    assert got[0] == msgs[0] and got[-1] == msgs[-1]
    assert len(got) >= N * 0.8


def test_not_a_flight_log(tmp_path: Path) -> None:
    for name, content in [("empty.mcap", b""), ("text.mcap", b"hello, world\n" * 10)]:
        p = tmp_path / name
        p.write_bytes(content)
        with pytest.raises(FlightLogError, match=name):
            read_flight(p)
    with pytest.raises(FlightLogError, match="cannot read"):
        read_flight(tmp_path / "missing.mcap")
