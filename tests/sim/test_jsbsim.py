"""JSBSim as a second flight engine: a short c172p flight (the model ships inside the jsbsim
wheel) through our autopilot, wind and sensors, read back from its flight log and checked for
physical consistency against its own truth."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pytest

jsbsim = pytest.importorskip(
    "jsbsim", reason="the optional 'jsbsim' extra is not installed (pip install -e '.[jsbsim]')"
)

from shared import earth, keys  # noqa: E402
from shared.flightlog import FlightLog, read_flight  # noqa: E402
from shared.messages import Airspeed, GnssPos, ImuSample, Reference  # noqa: E402
from shared.rotations import quat_exp, quat_mult, quat_normalize, quat_to_dcm  # noqa: E402
from vdm_estimator.sim import layout as L  # noqa: E402, N812
from vdm_estimator.sim.cli import add_parser, run  # noqa: E402
from vdm_estimator.sim.jsbsim_engine import (  # noqa: E402
    JsbsimRun,
    flight_info_jsbsim,
    simulate_jsbsim,
)
from vdm_estimator.sim.output import write_flight  # noqa: E402
from vdm_estimator.sim.runner import SimSettings  # noqa: E402
from vdm_estimator.sim.sensors import air_relative_body, antenna_truth, imu_truth  # noqa: E402

AIRCRAFT = Path(jsbsim.get_default_root_dir()) / "aircraft"
DURATION = 40.0


@pytest.fixture(scope="module")
def c172(tmp_path_factory: pytest.TempPathFactory) -> tuple[JsbsimRun, Path]:
    """40 s of the ``short`` scenario on the c172p, integrated at 200 Hz, and its flight log."""
    jr = simulate_jsbsim("short", AIRCRAFT, "c172p",
                         SimSettings(seed=2, duration_s=DURATION, sim_rate_hz=200))  # fmt: skip
    path = tmp_path_factory.mktemp("jsb") / "c172p.mcap"
    write_flight(jr.run, path, flight_info_jsbsim(jr))
    return jr, path


def _strapdown(r0: np.ndarray, v0: np.ndarray, q0: np.ndarray, f: np.ndarray, w: np.ndarray,
               dt: float) -> np.ndarray:  # fmt: skip
    """Positions (N+1, 3) [lat, lon, h] of a NED strapdown fed with averaged IMU samples."""
    r, v, q = r0.copy(), v0.copy(), q0.copy()
    out = [r.copy()]
    for fi, wi in zip(f, w, strict=True):
        w_ie = earth.omega_ie_n(float(r[0]))
        w_en = earth.omega_en_n(float(r[0]), float(r[2]), v)
        q_mid = quat_normalize(quat_mult(q, quat_exp(0.5 * wi * dt)))
        acc = quat_to_dcm(q_mid) @ fi - np.cross(2.0 * w_ie + w_en, v)
        acc[2] += earth.normal_gravity(float(r[0]), float(r[2]))
        v_new = v + acc * dt
        M, N = earth.radii(float(r[0]))
        vm = 0.5 * (v + v_new)
        r = r + dt * np.array([vm[0] / (M + r[2]), vm[1] / ((N + r[2]) * math.cos(r[0])), -vm[2]])
        v = v_new
        q = quat_normalize(
            quat_mult(quat_exp(-(w_ie + w_en) * dt), quat_mult(q, quat_exp(wi * dt)))
        )
        out.append(r.copy())
    return np.array(out)


def _horizontal_m(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    M, N = earth.radii(float(a[0, 0]))
    dn = (a[:, 0] - b[:, 0]) * (M + a[:, 2])
    de = (a[:, 1] - b[:, 1]) * (N + a[:, 2]) * np.cos(a[:, 0])
    return np.asarray(np.hypot(dn, de))


def test_imu_increments_integrate_to_the_truth_trajectory(c172: tuple[JsbsimRun, Path]) -> None:
    # Given the truth rows and the exact IMU averages JSBSim integrated (lever arm included)
    jr, _ = c172
    s, dt = jr.run.store, jr.run.dt_store
    f, w = imu_truth(s, dt)
    x = s[:, L.ST_X : L.ST_X + L.NX]
    r_bI = jr.aircraft.r_bI
    # When a strapdown starts from the truth at the IMU and runs 10 s (row 1000 = 10 s)
    k0, n = 1000, 1000
    R0 = quat_to_dcm(x[k0, L.X_Q : L.X_Q + 4])
    w0 = x[k0, L.X_W : L.X_W + 3]
    v_imu = x[k0, L.X_V : L.X_V + 3] + R0 @ np.cross(w0, r_bI)
    from vdm_estimator.sim.sensors import ned_offset_to_lla

    r_imu = ned_offset_to_lla(x[k0 : k0 + 1, 0:3], (R0 @ r_bI)[None, :])[0]
    pos = _strapdown(r_imu, v_imu, x[k0, L.X_Q : L.X_Q + 4], f[k0 : k0 + n], w[k0 : k0 + n], dt)
    # Then it stays on the truth (the IMU position) within 10 cm, height within 5 cm
    # (measured: 2.4 / 0.8 cm at 200 Hz, 1.0 / 0.3 cm at 500 Hz)
    R = np.stack([quat_to_dcm(q) for q in x[k0 : k0 + n + 1, L.X_Q : L.X_Q + 4]])
    truth = ned_offset_to_lla(x[k0 : k0 + n + 1, 0:3], R @ r_bI)
    err_h = _horizontal_m(truth, pos)
    assert err_h.max() < 0.1, f"horizontal drift {err_h.max():.3f} m in 10 s"
    assert np.abs(truth[:, 2] - pos[:, 2]).max() < 0.05
    # and the logged (noisy) IMU samples are these averages plus the sensor errors
    imu = [m for m in read_flight(c172[1]).stream(keys.IMU) if isinstance(m, ImuSample)]
    f_log = np.array([m.f_b for m in imu])
    assert len(imu) == len(f)
    assert np.median(np.abs(f_log - f)) < 0.3


def test_gnss_airspeed_and_truth_are_consistent(c172: tuple[JsbsimRun, Path]) -> None:
    jr, path = c172
    fl: FlightLog = read_flight(path)
    s = jr.run.store
    # air data: JSBSim's airspeed is |R^T (v - w)| of the truth with our wind
    V_b = air_relative_body(s)
    np.testing.assert_allclose(np.linalg.norm(V_b, axis=1), s[:, L.ST_VA], atol=1e-3)
    np.testing.assert_allclose(np.arctan2(V_b[:, 2], V_b[:, 0]), s[:, L.ST_VA + 1], atol=1e-4)
    # GNSS fixes within their noise of the truth antenna position (1-2 m Gauss-Markov + white)
    gp = [m for m in fl.stream(keys.GNSS_POS) if isinstance(m, GnssPos)]
    idx = np.array([(m.t_ns - fl.info.t0_ns) // 10_000_000 for m in gp])
    ant, _ = antenna_truth(s[idx], jr.aircraft.r_bG)
    err = _horizontal_m(ant, np.array([m.lla for m in gp]))
    assert np.median(err) < 4.0 and err.max() < 12.0
    # pitot airspeed within its noise of the truth
    asp = [m for m in fl.stream(keys.AIRSPEED) if isinstance(m, Airspeed)]
    ia = np.array([(m.t_ns - fl.info.t0_ns) // 10_000_000 for m in asp])
    assert np.median(np.abs(np.array([m.tas_mps for m in asp]) - s[ia, L.ST_VA])) < 1.0
    # the reference stream carries the deflections and propeller speed (rev/s) JSBSim flew
    ref = [m for m in fl.stream(keys.REFERENCE_TRUTH) if isinstance(m, Reference)]
    a = np.array([m.actuators for m in ref])
    assert a.shape[1] == 4
    assert np.all((a[:, 0] > 15.0) & (a[:, 0] < 60.0)), "c172p propeller 900-3600 rpm"
    assert np.ptp(a[:, 1]) > 0.01 and np.ptp(a[:, 2]) > 0.005, "aileron, elevator moved"
    assert np.all(np.abs(a[:, 1:]) < 0.5)
    assert fl.info.extra["simulator"].startswith("jsbsim")


def test_flies_the_mission_airborne(c172: tuple[JsbsimRun, Path]) -> None:
    jr, _ = c172
    s = jr.run.store
    h = s[:, L.ST_X + 2] - jr.run.h0
    # the short mission: a line at h0, then an orbit at h0 + 20 m
    assert h.min() > -15.0 and h.max() < 35.0, (h.min(), h.max())
    V = s[:, L.ST_VA]
    assert np.all(np.abs(V - jr.aircraft.airspeed) < 8.0)
    assert jr.run.cmds.shape[1] == 6 and len(jr.run.cmds) > 45 * DURATION


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_parser(p.add_subparsers())
    return p.parse_args(["simulate", *argv])


def test_cli_missing_aircraft_dir_or_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "f.mcap")
    base = ["--engine", "jsbsim", "--scenario", "short", "-o", out]
    assert run(_parse([*base, "--aircraft-dir", str(tmp_path / "none"), "--model", "c172p"])) == 1
    assert "no such directory" in capsys.readouterr().err
    assert run(_parse([*base, "--aircraft-dir", str(AIRCRAFT), "--model", "Rascal110"])) == 1
    err = capsys.readouterr().err
    assert "Rascal110" in err and "not found" in err and "c172p" in err
    assert run(_parse([*base, "--aircraft-dir", str(AIRCRAFT), "--model", "J3Cub"])) == 1
    assert "no JSBSim flight config for model 'J3Cub'" in capsys.readouterr().err
    assert run(_parse([*base, "--model", "c172p"])) == 2
    assert "--aircraft-dir" in capsys.readouterr().err
    assert not Path(out).exists()
