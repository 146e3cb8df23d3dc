"""JSBSim's quantities in our frames and units (the one place they are converted).

JSBSim works in feet, slugs and pounds-force; its body axes are x forward, y right, z down and
its local frame is North-East-Down, both as ours (docs/conventions.md), so no axis is flipped,
only units change. What we read (after ``FGFDMExec.run()``, i.e. at the new state):

- position: ``position/lat-geod-rad``, ``position/long-gc-rad`` (geodetic latitude, longitude on
  the WGS84 ellipsoid JSBSim uses) and ``position/geod-alt-ft`` (height above the ellipsoid)
  -> ``r = [lat, lon, h]``;
- ``velocities/v-{north,east,down}-fps`` (Earth-relative, NED) -> ``v_n``;
- ``attitude/{phi,theta,psi}-rad`` (Euler angles of the body w.r.t. local NED) -> ``q_nb``;
- ``velocities/{p,q,r}i-rad_sec`` (body rate w.r.t. the *inertial* frame) -> ``omega_b``
  (= omega_ib^b), and ``accelerations/{p,q,r}idot-rad_sec2`` -> its derivative;
- ``forces/fb{x,y,z}-total-lbs`` (aerodynamic + propulsive + ground reactions, no gravity) over
  ``inertia/mass-slugs`` -> the specific force ``f_b`` at the centre of mass;
- ``velocities/vt-fps``, ``aero/alpha-rad``, ``aero/beta-rad`` -> air data (JSBSim's alpha, beta
  are ours: ``atan2(w, u)``, ``asin(v / V)`` of the air-relative body velocity);
- the propeller speed property [rev/min] -> rev/s; deflections [rad], signs turned into ours at
  set-up (:mod:`vdm_estimator.sim.jsbsim_trim`).

Wind is *written*: ``atmosphere/wind-{north,east,down}-fps`` get our wind ``w_n`` (the velocity
of the air mass, NED, as JSBSim's), and JSBSim's own turbulence stays off, so both engines fly
through the same air.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

FT = 0.3048  # [m / ft]

#: per-step reads: f_b (3) [lbf], mass [slug], omega_ib^b (3), its derivative (3)
STEP_PROPS: tuple[str, ...] = (
    "forces/fbx-total-lbs", "forces/fby-total-lbs", "forces/fbz-total-lbs", "inertia/mass-slugs",
    "velocities/pi-rad_sec", "velocities/qi-rad_sec", "velocities/ri-rad_sec",
    "accelerations/pidot-rad_sec2", "accelerations/qidot-rad_sec2", "accelerations/ridot-rad_sec2",
)  # fmt: skip
#: per-row reads: lat, lon, h [ft], v_n (3) [ft/s], Euler angles (3), V [ft/s], alpha, beta
ROW_PROPS: tuple[str, ...] = (
    "position/lat-geod-rad", "position/long-gc-rad", "position/geod-alt-ft",
    "velocities/v-north-fps", "velocities/v-east-fps", "velocities/v-down-fps",
    "attitude/phi-rad", "attitude/theta-rad", "attitude/psi-rad",
    "velocities/vt-fps", "aero/alpha-rad", "aero/beta-rad",
)  # fmt: skip
WIND_PROPS = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")
INTEGRATORS = (
    "simulation/integrator/rate/rotational", "simulation/integrator/rate/translational",
    "simulation/integrator/position/rotational", "simulation/integrator/position/translational",
)  # fmt: skip
RECT_EULER, FROZEN = 1.0, 0.0  # JSBSim integrator codes: rectangular Euler, none (state held)


class JsbsimModelError(RuntimeError):
    """The JSBSim model cannot be found or loaded."""


def check_model(aircraft_dir: Path, model: str) -> Path:
    """The model's XML ``DIR/<model>/<model>.xml``; :class:`JsbsimModelError` naming the folder
    and listing the models there when it is missing."""
    aircraft_dir = Path(aircraft_dir)
    xml = aircraft_dir / model / f"{model}.xml"
    if not aircraft_dir.is_dir():
        raise JsbsimModelError(f"--aircraft-dir {aircraft_dir}: no such directory")
    if not xml.is_file():
        found = sorted(p.name for p in aircraft_dir.iterdir() if (p / f"{p.name}.xml").is_file())
        raise JsbsimModelError(
            f"--model {model!r}: {xml} not found (models in {aircraft_dir}: "
            f"{', '.join(found) or 'none'})"
        )
    return xml


def open_fdm(aircraft_dir: Path, model: str, dt: float) -> Any:
    """An ``FGFDMExec`` with ``DIR/<model>/<model>.xml`` loaded, output files off, step ``dt``.

    The engine and systems folders are looked up next to ``DIR`` (``DIR/../engine``,
    ``DIR/../systems``, JSBSim's layout) or inside the model's folder."""
    import jsbsim  # the optional extra; imported here so the rest of the package works without

    xml = check_model(aircraft_dir, model)
    aircraft_dir = Path(aircraft_dir)
    root = aircraft_dir.parent
    fdm = jsbsim.FGFDMExec(str(root), None)
    fdm.set_debug_level(0)
    fdm.disable_output()
    engine = root / "engine" if (root / "engine").is_dir() else aircraft_dir / model / "Engines"
    systems = root / "systems" if (root / "systems").is_dir() else aircraft_dir / model / "Systems"
    ok = fdm.load_model_with_paths(model, str(aircraft_dir), str(engine), str(systems))
    if not ok:
        raise JsbsimModelError(f"JSBSim could not load {xml} (run with jsbsim directly to see why)")
    fdm.set_dt(dt)
    return fdm


class Reader:
    """Property nodes of one FDM, read in bulk into our units."""

    def __init__(self, fdm: Any, rpm_prop: str, deflections: list[list[tuple[str, float]]]):
        pm = fdm.get_property_manager()

        def node(name: str) -> Any:
            n = pm.get_node(name)
            if n is None:
                raise JsbsimModelError(f"JSBSim property {name!r} does not exist in this model")
            return n

        self._step = [node(p) for p in STEP_PROPS]
        self._row = [node(p) for p in ROW_PROPS]
        self._rpm = node(rpm_prop)
        self._defl = [[(node(p), w) for p, w in terms] for terms in deflections]
        self._wind = [node(p) for p in WIND_PROPS]

    def step(self, out: np.ndarray) -> None:
        """``out`` (9,) = [f_b (3) m/s^2, omega_ib^b (3) rad/s, its derivative (3) rad/s^2]."""
        v = [n.get_double_value() for n in self._step]
        k = FT / v[3]
        out[0], out[1], out[2] = v[0] * k, v[1] * k, v[2] * k
        out[3:9] = v[4:10]

    def row(self, out: np.ndarray, signs: np.ndarray) -> None:
        """``out`` (16,) = [lat, lon, h, v_n (3), phi, theta, psi, V, alpha, beta, n [rev/s],
        deflections (3, our signs; zero-padded)]."""
        v = [n.get_double_value() for n in self._row]
        out[0:2] = v[0:2]
        out[2] = v[2] * FT
        out[3:6] = np.multiply(v[3:6], FT)
        out[6:9] = v[6:9]
        out[9] = v[9] * FT
        out[10:12] = v[10:12]
        out[12] = self._rpm.get_double_value() / 60.0
        out[13:16] = 0.0
        for j, terms in enumerate(self._defl):
            out[13 + j] = signs[j] * sum(w * n.get_double_value() for n, w in terms)

    def set_wind(self, w_n: np.ndarray) -> None:
        """Write our wind ``w_n`` (3,) [m/s] as JSBSim's steady wind."""
        for n, w in zip(self._wind, w_n, strict=True):
            n.set_double_value(float(w) / FT)


def quat_from_euler_many(eul: np.ndarray) -> np.ndarray:
    """q_nb (N, 4) of Euler angles (N, 3) [phi, theta, psi] (z-y-x, as shared.rotations)."""
    h = 0.5 * eul
    cr, sr = np.cos(h[:, 0]), np.sin(h[:, 0])
    cp, sp = np.cos(h[:, 1]), np.sin(h[:, 1])
    cy, sy = np.cos(h[:, 2]), np.sin(h[:, 2])
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=1)  # fmt: skip


def quat_from_euler_one(phi: float, theta: float, psi: float) -> np.ndarray:
    """q_nb (4,) of one set of Euler angles [rad]."""
    return quat_from_euler_many(np.array([[phi, theta, psi]]))[0]
