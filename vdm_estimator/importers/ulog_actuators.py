"""PX4 actuator topics and parameters -> the platform's normalised commands ``u``.

Sign convention of the result is ``docs/conventions.md`` (positive aileron rolls right, positive
elevator is trailing edge down, nose down; positive rudder gives a negative yaw moment). PX4's
torque setpoints have positive roll right, pitch up, yaw right, so the elevator and rudder flip.

Sources, in order of preference (``docs/log-format.md``):

1. ``actuator_servos`` (+ ``actuator_motors``), PX4 1.13+: surface ``i`` has type
   ``CA_SV_CS{i}_TYPE`` and torque effectiveness ``CA_SV_CS{i}_TRQ_R/P/Y``; the throttle is the
   motor whose rotor axis points forward (``CA_ROTOR{i}_AX``), else motor 0 on a plane;
2. ``actuator_controls_1`` (fixed-wing group of a VTOL) or ``actuator_controls_0``:
   roll, pitch, yaw, throttle = ``control[0..3]``;
3. ``actuator_outputs`` PWM with ``PWM_MAIN_FUNC{n}`` / ``PWM_AUX_FUNC{n}`` (101+k motor k, 201+k
   servo k), normalised with ``PWM_*_MIN{n}``, ``PWM_*_MAX{n}``, ``PWM_*_REV`` (bit n-1).

``--map NAME=[-]TOPIC[INDEX]`` overrides one command (value as logged, negated with ``-``;
``actuator_outputs`` PWM normalised as above or 1000-2000 us).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from vdm_estimator.importers.summary import ImportSummary
from vdm_estimator.importers.ulog_select import Table, Topics, instances

Params = dict[str, float]


class ActuatorMapError(ValueError):
    """No usable actuator mapping (the text says what is missing and how to override)."""


# CA_SV_CS{i}_TYPE values and their torque effectiveness when CA_SV_CS{i}_TRQ_* are absent
SURFACE_TYPES = {
    1: "left aileron",
    2: "right aileron",
    3: "elevator",
    4: "rudder",
    5: "left elevon",
    6: "right elevon",
    7: "left V-tail",
    8: "right V-tail",
    15: "single-channel aileron",
}
DEFAULT_TRQ = {
    1: (-0.5, 0.0, 0.0),
    2: (0.5, 0.0, 0.0),
    3: (0.0, 1.0, 0.0),
    4: (0.0, 0.0, 1.0),
    5: (-0.5, 0.5, 0.0),
    6: (0.5, 0.5, 0.0),
    15: (1.0, 0.0, 0.0),
}
MC_AIRFRAMES = {
    0: "multirotor",
    8: "multirotor with tilt",
    10: "helicopter",
    11: "helicopter",
    12: "helicopter",
}
VTOL_AIRFRAMES = {2: "standard VTOL", 3: "tiltrotor VTOL", 4: "tailsitter VTOL"}
MC_MAV_TYPES = {
    2: "quadrotor",
    3: "coaxial",
    4: "helicopter",
    13: "hexarotor",
    14: "octorotor",
    15: "tricopter",
}


@dataclass(frozen=True)
class MapSpec:
    """A user override: command ``name`` = ``gain`` * ``topic`` ``[index]``."""

    name: str
    topic: str
    index: int
    gain: float

    def __str__(self) -> str:
        return f"{'-' if self.gain < 0 else ''}{self.topic}[{self.index}]"


_MAP_RE = re.compile(r"^(\w+)=(-?)([\w:]+)\[(\d+)\]$")


def parse_map(text: str) -> MapSpec:
    """``"elevator=-actuator_servos[1]"`` -> :class:`MapSpec`; ValueError names the problem."""
    m = _MAP_RE.match(text.strip())
    if m is None:
        raise ValueError(
            f"--map {text!r}: expected NAME=[-]TOPIC[INDEX], e.g. elevator=-actuator_servos[1]"
        )
    return MapSpec(m.group(1), m.group(3), int(m.group(4)), -1.0 if m.group(2) else 1.0)


def vehicle_kind(params: Params, topics: Topics) -> tuple[str, str]:
    """(``fixed-wing`` | ``vtol`` | ``multicopter`` | ``other`` | ``unknown``, evidence)."""
    if "CA_AIRFRAME" in params:
        a = int(params["CA_AIRFRAME"])
        if a == 1:
            return "fixed-wing", "CA_AIRFRAME=1"
        if a in VTOL_AIRFRAMES:
            return "vtol", f"CA_AIRFRAME={a} ({VTOL_AIRFRAMES[a]})"
        if a in MC_AIRFRAMES:
            return "multicopter", f"CA_AIRFRAME={a} ({MC_AIRFRAMES[a]})"
        return "other", f"CA_AIRFRAME={a}"
    vs = topics.get("vehicle_status")
    if vs is not None and len(vs.get("timestamp", ())):
        if "is_vtol" in vs and np.any(vs["is_vtol"]):
            return "vtol", "vehicle_status.is_vtol"
        if "vehicle_type" in vs:
            vt = int(np.asarray(vs["vehicle_type"])[-1])
            if vt == 2:
                return "fixed-wing", "vehicle_status.vehicle_type=2"
            if vt == 1:
                return "multicopter", "vehicle_status.vehicle_type=1 (rotary wing)"
    if "MAV_TYPE" in params:
        t = int(params["MAV_TYPE"])
        if t == 1:
            return "fixed-wing", "MAV_TYPE=1"
        if t in MC_MAV_TYPES:
            return "multicopter", f"MAV_TYPE={t} ({MC_MAV_TYPES[t]})"
        if 19 <= t <= 25:
            return "vtol", f"MAV_TYPE={t}"
    return "unknown", "no CA_AIRFRAME, vehicle_status or MAV_TYPE in the log"


def _col(tab: Table, field: str, index: int, topic: str) -> np.ndarray:
    key = f"{field}[{index}]"
    if key not in tab:
        raise ActuatorMapError(f"topic {topic}: no field {key!r}")
    return np.asarray(tab[key], float)


def _hold(t_src: np.ndarray, v: np.ndarray, t: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(t_src, t, side="right") - 1, 0, len(t_src) - 1)
    return v[i]


def _pwm_group(topic: str) -> str:
    return "PWM_AUX" if topic.endswith(":1") else "PWM_MAIN"


def _pwm_norm(pwm: np.ndarray, params: Params, group: str, n: int, motor: bool) -> np.ndarray:
    lo = params.get(f"{group}_MIN{n}", 1000.0)
    hi = params.get(f"{group}_MAX{n}", 2000.0)
    if motor:
        return (pwm - lo) / (hi - lo)
    x = 2.0 * (pwm - lo) / (hi - lo) - 1.0
    rev = int(params.get(f"{group}_REV", 0))
    return -x if rev >> (n - 1) & 1 else x


@dataclass
class _Signals:
    """Normalised source signals on one time base [boot us]."""

    t: np.ndarray
    values: dict[str, np.ndarray]
    text: dict[str, str]


def _controls(topics: Topics, key: str, names: tuple[str, ...]) -> _Signals:
    tab = topics[key]
    t = np.asarray(tab["timestamp"], np.int64)
    r, p, y, thr = (_col(tab, "control", i, key) for i in range(4))
    vals = {"throttle": thr, "aileron": r, "elevator": -p, "rudder": -y}
    text = {
        "throttle": f"{key}[3]",
        "aileron": f"{key}[0]",
        "elevator": f"-{key}[1]",
        "rudder": f"-{key}[2]",
    }
    return _Signals(t, _with_elevons(vals, text, names), text)


def _with_elevons(
    vals: dict[str, np.ndarray], text: dict[str, str], names: tuple[str, ...]
) -> dict[str, np.ndarray]:
    if (
        "elevon_left" in names
        and "elevon_left" not in vals
        and {"aileron", "elevator"} <= set(vals)
    ):
        vals["elevon_left"] = vals["elevator"] + vals["aileron"]
        vals["elevon_right"] = vals["elevator"] - vals["aileron"]
        text["elevon_left"] = f"({text['elevator']}) + ({text['aileron']})"
        text["elevon_right"] = f"({text['elevator']}) - ({text['aileron']})"
    return vals


def _surfaces(
    servo: dict[int, np.ndarray],
    params: Params,
    src: dict[int, str],
    names: tuple[str, ...],
    summary: ImportSummary,
) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Servo signals by servo index -> aileron/elevator/rudder/elevons (conventions' signs)."""
    groups: dict[str, list[tuple[np.ndarray, str]]] = {"aileron": [], "elevator": [], "rudder": []}
    elevons: dict[str, tuple[np.ndarray, str]] = {}
    have_types = any(f"CA_SV_CS{i}_TYPE" in params for i in servo)
    for i, s in sorted(servo.items()):
        if have_types:
            typ = int(params.get(f"CA_SV_CS{i}_TYPE", 0))
        else:
            typ = {0: 15, 1: 3, 2: 4}.get(i, 0)  # the old default order aileron, elevator, rudder
        if typ not in SURFACE_TYPES:
            if typ:
                summary.skip(
                    f"servo {i} ({src[i]})", f"CA_SV_CS{i}_TYPE={typ} is not a primary surface"
                )
            continue
        d = DEFAULT_TRQ.get(typ, (0.0, 0.0, 0.0))
        trq = [params.get(f"CA_SV_CS{i}_TRQ_{a}", d[k]) for k, a in enumerate("RPY")]
        for gi, (g, sign) in enumerate((("aileron", 1.0), ("elevator", -1.0), ("rudder", -1.0))):
            if abs(trq[gi]) > 1e-6:
                gsign = sign * float(np.sign(trq[gi]))
                groups[g].append((gsign * s, f"{'-' if gsign < 0 else ''}{src[i]}"))
        if typ in (5, 6) and abs(trq[1]) > 1e-6:
            esign = -float(np.sign(trq[1]))
            elevons["elevon_left" if typ == 5 else "elevon_right"] = (
                esign * s,
                f"{'-' if esign < 0 else ''}{src[i]}",
            )
    if not have_types:
        summary.warnings.append(
            "no CA_SV_CS*_TYPE parameters: servo 0 taken as aileron, 1 elevator, 2 rudder "
            "(override with --map)"
        )
    vals: dict[str, np.ndarray] = {}
    text: dict[str, str] = {}
    for g, items in groups.items():
        if items:
            vals[g] = np.mean([v for v, _ in items], axis=0)
            text[g] = " avg ".join(t for _, t in items) if len(items) > 1 else items[0][1]
    for k, (v, t) in elevons.items():
        vals[k], text[k] = v, t
    return _with_elevons(vals, text, names), text


def _throttle_motor(params: Params, n_motors: int, kind: str, summary: ImportSummary) -> int:
    ax = [params.get(f"CA_ROTOR{i}_AX", 0.0) for i in range(n_motors)]
    forward = [i for i, a in enumerate(ax) if a > 0.5]
    if forward:
        return forward[0]
    if kind == "vtol":
        summary.warnings.append(
            f"VTOL without a forward rotor axis (CA_ROTOR*_AX): throttle from motor {n_motors - 1}"
        )
        return n_motors - 1
    return 0


def _servos(
    topics: Topics, params: Params, kind: str, names: tuple[str, ...], summary: ImportSummary
) -> _Signals:
    tab = topics["actuator_servos"]
    t = np.asarray(tab["timestamp"], np.int64)
    servo = {i: np.asarray(tab[f"control[{i}]"], float) for i in range(8) if f"control[{i}]" in tab}
    src = {i: f"actuator_servos[{i}]" for i in servo}
    vals, text = _surfaces(servo, params, src, names, summary)
    motors = topics.get("actuator_motors")
    if motors is not None and len(motors.get("timestamp", ())):
        n = sum(1 for k in motors if k.startswith("control["))
        j = _throttle_motor(params, n, kind, summary)
        thr = _col(motors, "control", j, "actuator_motors")
        vals["throttle"] = _hold(np.asarray(motors["timestamp"], np.int64), thr, t)
        text["throttle"] = f"actuator_motors[{j}]"
    return _Signals(t, vals, text)


def _outputs(
    topics: Topics, params: Params, kind: str, names: tuple[str, ...], summary: ImportSummary
) -> _Signals | None:
    servo: dict[int, np.ndarray] = {}
    src: dict[int, str] = {}
    motor: dict[int, tuple[np.ndarray, str]] = {}
    t: np.ndarray | None = None
    for key in instances(topics, "actuator_outputs")[:2]:
        tab, group = topics[key], _pwm_group(key)
        if not len(tab.get("timestamp", ())):
            continue
        tk = np.asarray(tab["timestamp"], np.int64)
        t = tk if t is None else t
        for n in range(1, 17):
            func = int(params.get(f"{group}_FUNC{n}", 0))
            if f"output[{n - 1}]" not in tab or not func:
                continue
            pwm = _hold(tk, np.asarray(tab[f"output[{n - 1}]"], float), t)
            if 101 <= func <= 112:
                motor[func - 101] = (_pwm_norm(pwm, params, group, n, True), f"{key}[{n - 1}]")
            elif 201 <= func <= 208:
                servo[func - 201] = _pwm_norm(pwm, params, group, n, False)
                src[func - 201] = f"{key}[{n - 1}] (PWM)"
    if t is None or not (servo or motor):
        return None
    vals, text = _surfaces(servo, params, src, names, summary) if servo else ({}, {})
    if motor:
        j = _throttle_motor(params, max(motor) + 1, kind, summary)
        if j in motor:
            vals["throttle"], text["throttle"] = motor[j][0], motor[j][1] + " (PWM)"
    return _Signals(t, vals, text)


def _override(topics: Topics, params: Params, spec: MapSpec) -> tuple[np.ndarray, np.ndarray]:
    if spec.topic not in topics:
        raise ActuatorMapError(
            f"--map {spec.name}: topic {spec.topic} is not in the log "
            f"(has {', '.join(sorted(topics))})"
        )
    tab = topics[spec.topic]
    t = np.asarray(tab["timestamp"], np.int64)
    if spec.topic.startswith("actuator_outputs"):
        pwm = _col(tab, "output", spec.index, spec.topic)
        v = _pwm_norm(pwm, params, _pwm_group(spec.topic), spec.index + 1, spec.name == "throttle")
    else:
        v = _col(tab, "control", spec.index, spec.topic)
    return t, spec.gain * v


def _auto(
    topics: Topics, params: Params, kind: str, names: tuple[str, ...], summary: ImportSummary
) -> _Signals | None:
    def has(k: str) -> bool:
        return k in topics and len(topics[k].get("timestamp", ())) > 0

    if has("actuator_servos"):
        for k in ("actuator_controls_0", "actuator_controls_1"):
            if has(k):
                summary.skip(k, "actuator_servos/actuator_motors present (PX4 1.13+ allocation)")
        return _servos(topics, params, kind, names, summary)
    if kind == "vtol" and has("actuator_controls_1"):
        if has("actuator_controls_0"):
            summary.skip("actuator_controls_0", "multicopter group of a VTOL")
        return _controls(topics, "actuator_controls_1", names)
    if has("actuator_controls_0"):
        if kind == "vtol":
            summary.warnings.append(
                "VTOL log without actuator_controls_1: commands from actuator_controls_0, "
                "the multicopter group in hover"
            )
        return _controls(topics, "actuator_controls_0", names)
    if has("actuator_outputs"):
        sig = _outputs(topics, params, kind, names, summary)
        if sig is None:
            summary.skip(
                "actuator_outputs",
                "no PWM_MAIN_FUNCn / PWM_AUX_FUNCn parameters: the mixer is not in the log",
            )
        return sig
    return None


def command_table(
    topics: Topics,
    params: Params,
    names: tuple[str, ...],
    overrides: tuple[MapSpec, ...],
    summary: ImportSummary,
) -> tuple[np.ndarray, np.ndarray]:
    """(boot times [us] (N,), commands (N, len(names))) in the platform's ``u`` order, clipped
    to throttle [0, 1], surfaces [-1, 1]; rows with a non-finite value dropped."""
    kind, why = vehicle_kind(params, topics)
    summary.vehicle = f"{kind} ({why})"
    by_name = {s.name: s for s in overrides}
    for s in overrides:
        if s.name not in names:
            raise ActuatorMapError(
                f"--map {s.name}: not a command of this platform ({', '.join(names)})"
            )
    missing = [n for n in names if n not in by_name]
    if kind == "multicopter" and missing:
        raise ActuatorMapError(
            f"this log is from a multicopter ({why}): its motor outputs are not fixed-wing "
            f"surfaces; if it is a plane, name every command with --map ({', '.join(missing)})"
        )
    if kind in ("unknown", "other"):
        summary.warnings.append(f"vehicle type {kind} ({why}): the mapping assumes a fixed-wing")
    sig = _auto(topics, params, kind, names, summary) if missing else None
    if missing and (sig is None or any(n not in sig.values for n in missing)):
        have = sorted(sig.values) if sig is not None else []
        raise ActuatorMapError(
            "no actuator mapping for "
            + ", ".join(n for n in missing if n not in have)
            + " (looked for actuator_servos/actuator_motors, actuator_controls_0/1, "
            "actuator_outputs with PWM_*_FUNC parameters); name them with --map NAME=TOPIC[INDEX]"
        )
    if sig is None:
        t0, _ = _override(topics, params, overrides[0])
        sig = _Signals(t0, {}, {})
    cols = []
    for n in names:
        if n in by_name:
            ts, v = _override(topics, params, by_name[n])
            cols.append(_hold(ts, v, sig.t))
            summary.mapping[n] = f"{by_name[n]} (--map)"
        else:
            cols.append(sig.values[n])
            summary.mapping[n] = sig.text[n]
    u = np.column_stack(cols)
    u[:, 0] = np.clip(u[:, 0], 0.0, 1.0)
    u[:, 1:] = np.clip(u[:, 1:], -1.0, 1.0)
    ok = np.all(np.isfinite(u), axis=1)
    return sig.t[ok], u[ok]
