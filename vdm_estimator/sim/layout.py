"""Index layout of the flat arrays shared between Python and the numba-compiled simulation loop.

Numba cannot take dataclasses or dicts, so the truth parameters (``P``), the autopilot settings
(``AP``), the integration state (``X``) and the stored truth rows (``ST``) are float64 arrays
whose element indices are named here once.
"""

from __future__ import annotations

# --- truth parameters P -------------------------------------------------------------------
P_NAMES: tuple[str, ...] = (
    # mass, inertia, geometry
    "mass", "Jx", "Jy", "Jz", "Jxz", "S", "b", "c", "D", "rho0",
    # lift / drag with stall blending (Beard & McLain style)
    "CL0", "CLa", "CLq", "CLde", "CD0", "CDa", "k_ind", "CDq", "CDde", "CDda", "CDdr", "CDb2",
    "M_blend", "alpha0",
    # pitch
    "Cm0", "Cma", "Cmq", "Cmde",
    # lateral
    "CY0", "CYb", "CYp", "CYr", "CYda", "CYdr",
    "Cl0", "Clb", "Clp", "Clr", "Clda", "Cldr",
    "Cn0", "Cnb", "Cnp", "Cnr", "Cnda", "Cndr",
    # propeller and motor
    "CT0", "CT1", "CT2", "CQ0", "CQ1", "CQ2", "KQ", "R_motor", "i0", "V_max", "J_rotor",
    # actuators
    "tau_servo", "rate_servo", "defl_max", "off_1", "off_2", "off_3",
    # platform kind (0 conventional, 1 delta wing) and IMU lever arm
    "delta_wing", "rIx", "rIy", "rIz",
)  # fmt: skip
P_INDEX: dict[str, int] = {n: i for i, n in enumerate(P_NAMES)}
NP = len(P_NAMES)

MASS, JX, JY, JZ, JXZ, S_REF, B_SPAN, C_CHORD, D_PROP, RHO0 = range(10)
CL0, CLA, CLQ, CLDE, CD0, CDA, K_IND, CDQ, CDDE, CDDA, CDDR, CDB2, M_BLEND, ALPHA0 = range(10, 24)
CM0, CMA, CMQ, CMDE = range(24, 28)
CY0, CYB, CYP, CYR, CYDA, CYDR = range(28, 34)
CLL0, CLLB, CLLP, CLLR, CLLDA, CLLDR = range(34, 40)
CN0, CNB, CNP, CNR, CNDA, CNDR = range(40, 46)
CT0, CT1, CT2, CQ0, CQ1, CQ2, KQ, R_MOTOR, I0, V_MAX, J_ROTOR = range(46, 57)
TAU_SERVO, RATE_SERVO, DEFL_MAX, OFF_1, OFF_2, OFF_3 = range(57, 63)
DELTA_WING, RIX, RIY, RIZ = range(63, 67)

# --- integration state X --------------------------------------------------------------------
# r = [lat, lon, h], v_n, q_nb, omega_b (= omega_ib^b), actuators a (4; delta wing: [n, dL, dR, 0]),
# running integrals of the specific force at the IMU and of omega_b (for averaged IMU samples).
X_R, X_V, X_Q, X_W, X_A, X_SF, X_SW = 0, 3, 6, 10, 13, 17, 20
NX = 23

# --- stored truth row ST --------------------------------------------------------------------
ST_T = 0  # time since start [s]
ST_X = 1  # NX state elements
ST_WDOT = ST_X + NX  # angular acceleration (3)
ST_WIND = ST_WDOT + 3  # wind w_n (3)
ST_FB = ST_WIND + 3  # specific force at the centre of mass, body (3)
ST_VA = ST_FB + 3  # airspeed, alpha, beta
ST_U = ST_VA + 3  # command u held at this instant (4)
NST = ST_U + 4

# --- autopilot settings AP ------------------------------------------------------------------
AP_NAMES: tuple[str, ...] = (
    "lat0", "lon0", "h0", "u_thr_trim", "u_e_trim", "u_a_trim", "u_r_trim", "theta_trim",
    "k_chi", "ki_chi", "phi_max", "k_phi", "k_p", "k_theta", "k_q", "theta_max",
    "k_h", "ki_h", "k_V", "ki_V", "k_r", "k_beta", "climb_rate", "chi_inf", "k_path",
    "k_orbit", "loop_leg", "k_turn",
)  # fmt: skip
AP_INDEX: dict[str, int] = {n: i for i, n in enumerate(AP_NAMES)}
NAP = len(AP_NAMES)
(
    A_LAT0, A_LON0, A_H0, A_THR_TRIM, A_E_TRIM, A_A_TRIM, A_R_TRIM, A_THETA_TRIM,
    A_K_CHI, A_KI_CHI, A_PHI_MAX, A_K_PHI, A_K_P, A_K_THETA, A_K_Q, A_THETA_MAX,
    A_K_H, A_KI_H, A_K_V, A_KI_V, A_K_R, A_K_BETA, A_CLIMB_RATE, A_CHI_INF, A_K_PATH,
    A_K_ORBIT, A_LOOP_LEG, A_K_TURN,
) = range(NAP)  # fmt: skip

# --- mission legs (rows of the legs array) ----------------------------------------------------
# type: 0 line (p0 -> p1), 1 orbit (centre p0, radius L_R, direction L_DIR, +1 clockwise)
L_TYPE, L_N0, L_E0, L_N1, L_E1, L_R, L_DIR, L_H, L_V, L_DUR, L_SWEEP = range(11)
L_EXC, L_EXC_AMP, L_EXC_PERIOD = 11, 12, 13
NL = 14
LEG_LINE, LEG_ORBIT = 0, 1
EXC_NONE, EXC_DOUBLETS, EXC_MULTISINE, EXC_THROTTLE = 0, 1, 2, 3
