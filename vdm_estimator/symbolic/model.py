"""State dynamics (VDMNav eq. (1)-(6)) and observation models (eq. (17)-(20) + complementary).

:func:`build_model` returns one straight-line :class:`Program` holding all intermediates, the
state derivative ``f``, the error-state rate rows used for ``F`` and the observations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from vdm_estimator.symbolic import earth
from vdm_estimator.symbolic.aero import air_data, thrust, wind_to_body
from vdm_estimator.symbolic.layout_spec import Layout
from vdm_estimator.symbolic.program import Program
from vdm_estimator.symbolic.quat import quat_mult, quat_to_dcm, skew

SENSORS = ("imu", "gnss_pos", "gnss_vel", "baro", "airspeed", "rpm")


@dataclass
class Model:
    """Symbolic model of one layout.

    x, u, p, w: symbol vectors; f: x_dot (n_x); rate: error-rate rows (n_dx) before the
    position-row scaling ``d_pos`` (D of eq. (1)); pos_corr: diagonal of D_dot D^-1 (3);
    omega_eff: the body rate driving the quaternion (3); obs: sensor -> expressions.
    """

    layout: Layout
    prog: Program
    x: list[sp.Symbol]
    u: list[sp.Symbol]
    p: list[sp.Symbol]
    w: list[sp.Symbol]
    f: list[sp.Expr] = field(default_factory=list)
    rate: list[sp.Expr] = field(default_factory=list)
    d_pos: list[sp.Expr] = field(default_factory=list)
    pos_corr: list[sp.Expr] = field(default_factory=list)
    omega_eff: list[sp.Expr] = field(default_factory=list)
    dinv_pos: list[sp.Expr] = field(default_factory=list)
    obs: dict[str, list[sp.Expr]] = field(default_factory=dict)


def _inertia(P: dict[str, sp.Symbol]) -> sp.Matrix:
    """Inertia tensor; products of inertia are +integrals (I = [[Ixx, -Ixy, -Ixz], ...])."""
    return sp.Matrix(
        [
            [P["Ixx"], -P["Ixy"], -P["Ixz"]],
            [-P["Ixy"], P["Iyy"], -P["Iyz"]],
            [-P["Ixz"], -P["Iyz"], P["Izz"]],
        ]
    )


def build_model(layout: Layout, with_noise: bool = False) -> Model:
    """Derive f, the error-rate rows and the observations of ``layout``.

    With ``with_noise`` the process-noise vector w enters the dynamics (for G): body force
    noise rotated to NED in eq. (2), angular-acceleration noise in (4), and additive random
    walks on actuators, coefficients (full only), wind, biases, the mean wind and the baro offset.
    """
    plat = layout.platform
    x, u, p = layout.x_syms(), layout.u_syms(), layout.p_syms()
    w = [sp.Symbol(f"w_{i}", real=True) for i in range(layout.n_w)] if with_noise else []
    X = {s.name: s for s in x}
    P = {s.name: s for s in p}
    S = X | P
    prog = Program()
    lat, h = X["lat"], X["h"]
    v_n = sp.Matrix([X["vN"], X["vE"], X["vD"]])
    q = sp.Matrix([X[f"q{i}"] for i in range(4)])
    om = sp.Matrix([X["wx"], X["wy"], X["wz"]])
    w_n = sp.Matrix([X["wN"], X["wE"], X["wD"]])
    C = {c: S[c] for c in plat.coefficients}
    a = {n: X[f"a_{n}"] for n in plat.actuators}
    rm_e, rn_e = earth.radii(lat)
    RM, RN = prog.add("RM", rm_e), prog.add("RN", rn_e)
    dinv = [prog.add("dinv_0", 1 / (RM + h)), prog.add("dinv_1", 1 / ((RN + h) * sp.cos(lat))), -1]
    R = sp.Matrix(3, 3, lambda i, j: prog.add(f"R{i}{j}", quat_to_dcm(q)[i, j]))
    wie = prog.add_vec("wie", earth.omega_ie_n(lat))
    wen = prog.add_vec("wen", earth.omega_en_n(lat, h, v_n, RM, RN))
    g = prog.add("g", earth.normal_gravity(lat, h))
    air = air_data(prog, R, v_n, w_n, om, P)
    aer = plat.aero(air, a, C, P)
    F_w = prog.add_vec("Fw", aer.F_w)
    M_b = prog.add_vec("Mb", aer.M_b)
    F_T = thrust(prog, air, a["n"], C, P)
    F_body = wind_to_body(prog, air, F_w)
    f_b = prog.add_vec("fb", (sp.Matrix([F_T, 0, 0]) + F_body) / P["m"])
    noise = layout.noise_offsets()

    def wv(block: str) -> sp.Matrix:
        s0, n = noise[block]
        return sp.Matrix(w[s0 : s0 + n]) if with_noise else sp.zeros(n, 1)

    r_dot = [dinv[0] * v_n[0], dinv[1] * v_n[1], -v_n[2]]
    v_dot = R * (f_b + wv("force")) + sp.Matrix([0, 0, g]) - (skew(wen) + 2 * skew(wie)) * v_n
    v_dot = prog.add_vec("vdot", v_dot)
    w_eff = prog.add_vec("weff", om - R.T * (wie + wen))
    q_dot = quat_mult(q, sp.Matrix([0, *w_eff])) / 2
    Ib = _inertia(P)
    Iinv = sp.Matrix(3, 3, lambda i, j: prog.add(f"Iinv{i}{j}", Ib.adjugate()[i, j] / Ib.det()))
    om_dot = prog.add_vec("omdot", Iinv * (M_b - om.cross(Ib * om)) + wv("ang_acc"))
    acts = list(plat.actuators)
    a_dot = [
        (P[f"gain_{n}"] * u[i] + P[f"offset_{n}"] - a[n]) / P[f"tau_{n}"] + wv("act")[i]
        for i, n in enumerate(acts)
    ]
    coef_dot = list(wv("coef")) if layout.variant == "full" else []
    tail = [*a_dot, *wv("wind"), *wv("bias_f"), *wv("bias_w"), *wv("wind_mean"), *wv("baro_bias")]
    m = Model(layout, prog, x, u, p, w)
    m.f = [*r_dot, *v_dot, *q_dot, *om_dot, *coef_dot, *tail]
    m.rate = [*r_dot, *v_dot, *w_eff, *om_dot, *coef_dot, *tail]
    m.d_pos = [RM + h, (RN + h) * sp.cos(lat), sp.Integer(-1)]
    lat_dot, h_dot = r_dot[0], r_dot[2]
    m.pos_corr = [
        (sp.diff(rm_e, lat) * lat_dot + h_dot) / (RM + h),
        (sp.diff(rn_e, lat) * lat_dot + h_dot) / (RN + h) - sp.tan(lat) * lat_dot,
        sp.Integer(0),
    ]
    m.omega_eff = list(w_eff)
    m.dinv_pos = dinv
    _observations(m, R, f_b, om_dot, wie, dinv, air.V_b[0])
    return m


def _observations(
    m: Model,
    R: sp.Matrix,
    f_b: sp.Matrix,
    om_dot: sp.Matrix,
    wie: sp.Matrix,
    dinv: list[sp.Expr],
    V_x: sp.Expr,
) -> None:
    """Eq. (17)-(20), barometric height, pitot airspeed and propeller RPM."""
    X = {s.name: s for s in m.x}
    P = {s.name: s for s in m.p}
    om = sp.Matrix([X["wx"], X["wy"], X["wz"]])
    r_I = sp.Matrix([P["r_bI_x"], P["r_bI_y"], P["r_bI_z"]])
    r_G = sp.Matrix([P["r_bG_x"], P["r_bG_y"], P["r_bG_z"]])
    b_f = sp.Matrix([X["bfx"], X["bfy"], X["bfz"]])
    b_w = sp.Matrix([X["bwx"], X["bwy"], X["bwz"]])
    acc = f_b + om_dot.cross(r_I) + om.cross(om.cross(r_I)) + b_f
    m.obs["imu"] = [*acc, *(om + b_w)]
    lever_n = m.prog.add_vec("lev_n", R * r_G)
    m.obs["gnss_pos"] = [X["lat"] + dinv[0] * lever_n[0], X["lon"] + dinv[1] * lever_n[1],
                         X["h"] - lever_n[2]]  # fmt: skip
    v_n = sp.Matrix([X["vN"], X["vE"], X["vD"]])
    m.obs["gnss_vel"] = list(v_n + R * om.cross(r_G) - wie.cross(lever_n))
    m.obs["baro"] = [X["h"] + X["bbaro"]]
    m.obs["airspeed"] = [V_x]
    m.obs["rpm"] = [60 * X["a_n"]]
