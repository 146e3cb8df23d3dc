"""Benchmark (not a test): write/read a 30-minute-like flight.

Run: .venv/bin/python tests/flightlog/bench_flightlog.py [N_IMU]
"""

import os
import sys
import time

from shared import keys
from shared import messages as m
from shared.flightlog import FlightInfo, FlightLogWriter, read_flight

PATH = "/tmp/vdmnav_bench.mcap"
N = int(sys.argv[1]) if len(sys.argv) > 1 else 200000
info = FlightInfo("bench", "tp2", 1_400_000_000_000_000_000, N / 100, ((60.0, 30.0),), seed=1)
t0 = info.t0_ns
imu = [
    m.ImuSample(
        t_ns=t0 + i * 10_000_000,
        source="sim",
        f_b=(0.1, 0.2, -9.8),
        omega_b=(0.01, 0.02, 0.03),
        dt_s=0.01,
    )
    for i in range(N)
]
# ~200k other: gnss 10Hz pos+vel, baro 50, airspeed 50, cc 50, rpm 50 -> per imu-100Hz step:
others = []
for i in range(0, N, 2):
    t = t0 + i * 10_000_000
    others.append(
        (keys.CC, m.ControlCommand(t_ns=t, source="ap", u=(0.5, 0.1, -0.1, 0.0)), t + 1000)
    )
    if i % 4 == 0:
        others.append((keys.BARO, m.Baro(t_ns=t, source="s", h_m=100.0, sigma_m=0.5), t))
    if i % 4 == 2:
        others.append(
            (keys.AIRSPEED, m.Airspeed(t_ns=t, source="s", tas_mps=20.0, sigma_mps=0.5), t)
        )
    if i % 10 == 0:
        others.append(
            (
                keys.GNSS_POS,
                m.GnssPos(t_ns=t, source="g", lla=(0.8, 0.1, 300.0), sigma_ned=(1.0, 1.0, 2.0)),
                t + 50_000_000,
            )
        )
        others.append(
            (
                keys.GNSS_VEL,
                m.GnssVel(t_ns=t, source="g", v_n=(20.0, 1.0, 0.0), sigma_n=(0.1, 0.1, 0.1)),
                t + 50_000_000,
            )
        )
print("messages", N + len(others))
t = time.perf_counter()
with FlightLogWriter(PATH, info) as w:
    for x in imu:
        w.write(keys.IMU, x)
    for s, x, lt in others:
        w.write(s, x, lt)
print("write %.2f s" % (time.perf_counter() - t))
print("size MB", os.path.getsize(PATH) / 1e6)
t = time.perf_counter()
log = read_flight(PATH)
print("read_flight %.2f s" % (time.perf_counter() - t), log.errors)
t = time.perf_counter()
a = {s: log.arrays(s) for s in log.suffixes()}
print("arrays %.2f s" % (time.perf_counter() - t))
t = time.perf_counter()
n = sum(1 for _ in log.messages())
print("messages() %.2f s" % (time.perf_counter() - t), n)
assert log.stream(keys.IMU) == imu
