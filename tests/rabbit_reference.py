"""An independent symbolic model of the planar 5-link walker RABBIT, derived with sympy.

Written from the published RABBIT parameters and the Lagrangian alone; it does not import
biped_pin. The tests compare the package (Pinocchio, loading a URDF) against it.

Robot (SI units): torso m = 12 kg, COM 0.24 m from the hip, I = 1.33 kg m^2 about the COM,
length 0.63 m; each thigh m = 6.8 kg, COM 0.11 m from the hip, I = 0.47 kg m^2, length 0.4 m;
each shin m = 3.2 kg, COM 0.24 m from the knee, I = 0.2 kg m^2, length 0.4 m; point feet (the toe
is 0.4 m along the shin from the knee); g = 9.81 m/s^2 along -z. Total mass 32 kg.

Conventions:

- The motion is in the x-z plane (x forward, z up); planar points are ``[x, z]``.
- Every rotation is about +y: a link at absolute angle ``phi`` points along
  ``e(phi) = (sin phi, cos phi)`` in (x, z), so positive angles tip +z toward +x. Every link points
  along its own +z axis: with all angles zero the legs point UP from the hip; a vertical leg
  pointing down has absolute angle pi.
- Pinned (stance) coordinates ``q = [theta, hR, kR, hL, kL]``: theta is the absolute torso pitch
  (upright at 0), hR / hL the hip joints (thigh relative to torso), kR / kL the knees (shin
  relative to thigh). Absolute angles: thigh = theta + h, shin = theta + h + k. The RIGHT leg is
  the stance leg; its toe is fixed at the world origin, so
  ``hip = -(0.4 e(theta+hR) + 0.4 e(theta+hR+kR))``.
- ``T = sum 1/2 m |v_com|^2 + 1/2 I (d abs_angle/dt)^2``, ``V = sum m g z_com``;
  ``D(q) ddq + C(q, dq) dq + G(q) = 0`` (no actuation here), C from the Christoffel symbols, so
  dD/dt - 2C is skew-symmetric.
- Extended (unpinned) coordinates ``qe = [px, pz, theta, hR, kR, hL, kL]``, (px, pz) the position
  of the right toe; the whole robot translates with it. De does not depend on (px, pz).
- Impact of the left (swing) toe: ``[[De, -E^T], [E, 0]] [dqe+; F] = [De dqe-; 0]`` with
  ``dqe- = [0, 0, dq-]`` and E the Jacobian of the left toe with respect to qe; F is the impulse
  ``[F_x, F_z]`` (N s) on the left toe. The relabelling swaps (hR, kR) <-> (hL, kL).

The sympy expressions are built once at import and lambdified to numpy (float64).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

# --- parameters -------------------------------------------------------------------------------
G_ACC = 9.81
M_TORSO, M_THIGH, M_SHIN = 12.0, 6.8, 3.2
I_TORSO, I_THIGH, I_SHIN = 1.33, 0.47, 0.2
L_TORSO, L_THIGH, L_SHIN = 0.63, 0.4, 0.4
C_TORSO, C_THIGH, C_SHIN = (
    0.24,
    0.11,
    0.24,
)  # COM offsets (torso, thigh from the hip; shin from knee)
TOTAL_MASS = M_TORSO + 2.0 * (M_THIGH + M_SHIN)

POSITION_KEYS = (
    "hip",
    "knee_right",
    "knee_left",
    "toe_right",
    "toe_left",
    "torso_com",
    "torso_top",
)

# --- symbols ----------------------------------------------------------------------------------
_th, _h_r, _k_r, _h_l, _k_l = sp.symbols("theta hR kR hL kL", real=True)
_dth, _dh_r, _dk_r, _dh_l, _dk_l = sp.symbols("dtheta dhR dkR dhL dkL", real=True)
_px, _pz, _dpx, _dpz = sp.symbols("px pz dpx dpz", real=True)

_Q = sp.Matrix([_th, _h_r, _k_r, _h_l, _k_l])
_DQ = sp.Matrix([_dth, _dh_r, _dk_r, _dh_l, _dk_l])
_QE = sp.Matrix([_px, _pz, _th, _h_r, _k_r, _h_l, _k_l])
_DQE = sp.Matrix([_dpx, _dpz, _dth, _dh_r, _dk_r, _dh_l, _dk_l])
_ARGS_Q = tuple(_Q)
_ARGS_X = (*_Q, *_DQ)


def _e(phi: sp.Expr) -> sp.Matrix:
    """Unit vector of a link at absolute angle phi, in (x, z)."""
    return sp.Matrix([sp.sin(phi), sp.cos(phi)])


def _build_points(base: sp.Matrix) -> tuple[dict, list]:
    """Key points and (mass, inertia, COM, absolute angle) of each link; right toe at ``base``."""
    a_torso = _th
    a_thigh_r, a_shin_r = _th + _h_r, _th + _h_r + _k_r
    a_thigh_l, a_shin_l = _th + _h_l, _th + _h_l + _k_l
    hip = base - (L_THIGH * _e(a_thigh_r) + L_SHIN * _e(a_shin_r))
    knee_r = hip + L_THIGH * _e(a_thigh_r)
    toe_r = knee_r + L_SHIN * _e(a_shin_r)
    knee_l = hip + L_THIGH * _e(a_thigh_l)
    toe_l = knee_l + L_SHIN * _e(a_shin_l)
    pts = {
        "hip": hip,
        "knee_right": knee_r,
        "knee_left": knee_l,
        "toe_right": toe_r,
        "toe_left": toe_l,
        "torso_com": hip + C_TORSO * _e(a_torso),
        "torso_top": hip + L_TORSO * _e(a_torso),
    }
    links = [
        (M_TORSO, I_TORSO, pts["torso_com"], a_torso),
        (M_THIGH, I_THIGH, hip + C_THIGH * _e(a_thigh_r), a_thigh_r),
        (M_SHIN, I_SHIN, knee_r + C_SHIN * _e(a_shin_r), a_shin_r),
        (M_THIGH, I_THIGH, hip + C_THIGH * _e(a_thigh_l), a_thigh_l),
        (M_SHIN, I_SHIN, knee_l + C_SHIN * _e(a_shin_l), a_shin_l),
    ]
    return pts, links


def _mass_matrix_expr(links: list, coords: sp.Matrix) -> sp.Matrix:
    """D = sum m Jv^T Jv + I Jw^T Jw, i.e. the Hessian of T in the velocities."""
    n = len(coords)
    D = sp.zeros(n, n)
    for m, inertia, p, angle in links:
        Jv = p.jacobian(coords)
        Jw = sp.Matrix([angle]).jacobian(coords)
        D += m * (Jv.T * Jv) + inertia * (Jw.T * Jw)
    return D.applyfunc(sp.expand)


def _christoffel_expr(D: sp.Matrix, coords: sp.Matrix, vel: sp.Matrix) -> sp.Matrix:
    n = len(coords)
    dD = [D.diff(coords[i]) for i in range(n)]  # dD[i][k, j] = dD_kj / dq_i
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(
                sp.Rational(1, 2) * (dD[i][k, j] + dD[j][k, i] - dD[k][i, j]) * vel[i]
                for i in range(n)
            )
    return C


# --- pinned model (right toe at the origin) ---------------------------------------------------
_PTS, _LINKS = _build_points(sp.Matrix([0, 0]))
_T_EXPR = sum(
    (
        sp.Rational(1, 2) * m * ((p.jacobian(_Q) * _DQ).T * (p.jacobian(_Q) * _DQ))[0]
        + sp.Rational(1, 2) * inertia * (sp.Matrix([angle]).jacobian(_Q) * _DQ)[0] ** 2
        for m, inertia, p, angle in _LINKS
    ),
    sp.Integer(0),
)
_V_EXPR = sum((m * G_ACC * p[1] for m, _, p, _ in _LINKS), sp.Integer(0))
_D_EXPR = _mass_matrix_expr(_LINKS, _Q)
_C_EXPR = _christoffel_expr(_D_EXPR, _Q, _DQ)
_CDQ_EXPR = _C_EXPR * _DQ
_G_EXPR = sp.Matrix([_V_EXPR]).jacobian(_Q).T
_COM_EXPR = sum((m * p for m, _, p, _ in _LINKS), sp.zeros(2, 1)) / TOTAL_MASS
_J_TOE_L_EXPR = _PTS["toe_left"].jacobian(_Q)

# --- extended model (right toe at (px, pz)) ---------------------------------------------------
_PTS_E, _LINKS_E = _build_points(sp.Matrix([_px, _pz]))
_DE_EXPR = _mass_matrix_expr(_LINKS_E, _QE)
_E_EXPR = _PTS_E["toe_left"].jacobian(_QE)
assert not (_DE_EXPR.free_symbols | _E_EXPR.free_symbols) & {_px, _pz}
_COM_JAC_E_EXPR = [p.jacobian(_QE) for _, _, p, _ in _LINKS_E]

# --- lambdified functions ---------------------------------------------------------------------
_D_F = sp.lambdify(_ARGS_Q, _D_EXPR, "numpy", cse=True)
_C_F = sp.lambdify(_ARGS_X, _C_EXPR, "numpy", cse=True)
_CDQ_F = sp.lambdify(_ARGS_X, _CDQ_EXPR, "numpy", cse=True)
_G_F = sp.lambdify(_ARGS_Q, _G_EXPR, "numpy", cse=True)
_T_F = sp.lambdify(_ARGS_X, _T_EXPR, "numpy", cse=True)
_V_F = sp.lambdify(_ARGS_Q, _V_EXPR, "numpy", cse=True)
_POS_F = sp.lambdify(
    _ARGS_Q, sp.Matrix.hstack(*[_PTS[k] for k in POSITION_KEYS]), "numpy", cse=True
)
_COM_F = sp.lambdify(_ARGS_Q, _COM_EXPR, "numpy", cse=True)
_J_TOE_L_F = sp.lambdify(_ARGS_Q, _J_TOE_L_EXPR, "numpy", cse=True)
_DE_F = sp.lambdify(_ARGS_Q, _DE_EXPR, "numpy", cse=True)
_E_F = sp.lambdify(_ARGS_Q, _E_EXPR, "numpy", cse=True)
_LINK_COM_F = sp.lambdify(
    _ARGS_Q, sp.Matrix.hstack(*[p for _, _, p, _ in _LINKS]), "numpy", cse=True
)
_LINK_COM_JAC_E_F = sp.lambdify(_ARGS_Q, _COM_JAC_E_EXPR, "numpy", cse=True)
_LINK_ANGLE_JAC_E = np.array(
    [
        [0, 0, 1, 0, 0, 0, 0],  # torso
        [0, 0, 1, 1, 0, 0, 0],  # right thigh
        [0, 0, 1, 1, 1, 0, 0],  # right shin
        [0, 0, 1, 0, 0, 1, 0],  # left thigh
        [0, 0, 1, 0, 0, 1, 1],  # left shin
    ],
    dtype=float,
)
_LINK_MASSES = np.array([M_TORSO, M_THIGH, M_SHIN, M_THIGH, M_SHIN])
_LINK_INERTIAS = np.array([I_TORSO, I_THIGH, I_SHIN, I_THIGH, I_SHIN])

EXPRESSIONS = {
    "D": _D_EXPR,
    "C": _C_EXPR,
    "G": _G_EXPR,
    "T": _T_EXPR,
    "V": _V_EXPR,
    "De": _DE_EXPR,
    "E": _E_EXPR,
    "positions": _PTS,
    "com": _COM_EXPR,
}
SYMBOLS = {"q": _Q, "dq": _DQ, "qe": _QE, "dqe": _DQE}


def _q5(q: np.ndarray) -> np.ndarray:
    """Pinned coordinates from q (length 5) or qe (length 7, the toe position is dropped)."""
    q = np.asarray(q, dtype=float).ravel()
    if q.shape == (7,):
        return q[2:]
    if q.shape != (5,):
        raise ValueError(f"expected q of length 5 (or qe of length 7), got shape {q.shape}")
    return q


def _dq5(dq: np.ndarray) -> np.ndarray:
    dq = np.asarray(dq, dtype=float).ravel()
    if dq.shape != (5,):
        raise ValueError(f"expected dq of length 5, got shape {dq.shape}")
    return dq


# --- public API -------------------------------------------------------------------------------
def total_mass() -> float:
    """Total mass of the robot (32 kg)."""
    return float(TOTAL_MASS)


def mass_matrix(q: np.ndarray) -> np.ndarray:
    """Pinned mass matrix D(q), shape (5, 5)."""
    return np.asarray(_D_F(*_q5(q)), dtype=float)


def coriolis_matrix(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Christoffel-form Coriolis matrix C(q, dq), shape (5, 5)."""
    return np.asarray(_C_F(*_q5(q), *_dq5(dq)), dtype=float)


def coriolis_times_dq(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """C(q, dq) dq, shape (5,)."""
    return np.asarray(_CDQ_F(*_q5(q), *_dq5(dq)), dtype=float).ravel()


def gravity_vector(q: np.ndarray) -> np.ndarray:
    """G(q) = dV/dq, shape (5,)."""
    return np.asarray(_G_F(*_q5(q)), dtype=float).ravel()


def forward_dynamics(q: np.ndarray, dq: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
    """ddq = D^-1 (tau - C dq - G); tau (5,) are generalized forces (zero if None)."""
    q, dq = _q5(q), _dq5(dq)
    rhs = -coriolis_times_dq(q, dq) - gravity_vector(q)
    if tau is not None:
        rhs = rhs + np.asarray(tau, dtype=float).ravel()
    return np.linalg.solve(mass_matrix(q), rhs)


def kinetic_energy(q: np.ndarray, dq: np.ndarray) -> float:
    """T(q, dq) of the pinned model (right toe at rest)."""
    return float(_T_F(*_q5(q), *_dq5(dq)))


def potential_energy(q: np.ndarray) -> float:
    """V(q) = sum m g z_com, right toe at z = 0."""
    return float(_V_F(*_q5(q)))


def positions(q: np.ndarray) -> dict[str, np.ndarray]:
    """Key points [x, z] (right toe at the origin): keys of ``POSITION_KEYS``."""
    P = np.asarray(_POS_F(*_q5(q)), dtype=float)
    return {k: P[:, i].copy() for i, k in enumerate(POSITION_KEYS)}


def link_com_positions(q: np.ndarray) -> np.ndarray:
    """COMs [x, z] of torso, right thigh, right shin, left thigh, left shin; shape (5, 2)."""
    return np.asarray(_LINK_COM_F(*_q5(q)), dtype=float).T.copy()


def com(q: np.ndarray) -> np.ndarray:
    """Whole-robot centre of mass [x, z], shape (2,)."""
    return np.asarray(_COM_F(*_q5(q)), dtype=float).ravel()


def swing_toe_jacobian(q: np.ndarray) -> np.ndarray:
    """d toe_left / dq of the pinned model, shape (2, 5)."""
    return np.asarray(_J_TOE_L_F(*_q5(q)), dtype=float)


def extended_mass_matrix(q: np.ndarray) -> np.ndarray:
    """De of qe = [px, pz, theta, hR, kR, hL, kL], shape (7, 7); q may be q (5) or qe (7)."""
    return np.asarray(_DE_F(*_q5(q)), dtype=float)


def extended_swing_toe_jacobian(q: np.ndarray) -> np.ndarray:
    """E = d toe_left / d qe, shape (2, 7); q may be q (5) or qe (7)."""
    return np.asarray(_E_F(*_q5(q)), dtype=float)


def angular_momentum(q: np.ndarray, dqe: np.ndarray, point: np.ndarray) -> float:
    """y-component of the angular momentum about a world point [x, z] (extended velocity).

    ``H = sum m ((z - pz) vx - (x - px) vz) + I d(abs_angle)/dt``, right toe at the origin;
    positive H is positive rotation about +y (tipping +z toward +x).
    """
    q = _q5(q)
    dqe = np.asarray(dqe, dtype=float).ravel()
    if dqe.shape != (7,):
        raise ValueError(f"expected dqe of length 7, got shape {dqe.shape}")
    point = np.asarray(point, dtype=float).ravel()
    coms = link_com_positions(q)
    jacs = [np.asarray(J, dtype=float) for J in _LINK_COM_JAC_E_F(*q)]
    H = 0.0
    for i in range(5):
        v = jacs[i] @ dqe
        r = coms[i] - point
        H += _LINK_MASSES[i] * (r[1] * v[0] - r[0] * v[1])
        H += _LINK_INERTIAS[i] * float(_LINK_ANGLE_JAC_E[i] @ dqe)
    return float(H)


def swap_legs(q: np.ndarray) -> np.ndarray:
    """[theta, hR, kR, hL, kL] -> [theta, hL, kL, hR, kR] (works for velocities too)."""
    q = _dq5(q)
    return q[[0, 3, 4, 1, 2]].copy()


def impact(q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
    """Rigid inelastic impact of the left toe; the right toe is at rest at the origin before it.

    Solves ``[[De, -E^T], [E, 0]] [dqe+; F] = [De dqe-; 0]`` with ``dqe- = [0, 0, dq]``.
    Returns ``dqe_plus`` (7,), ``impulse`` (2,) = [F_x, F_z] on the left toe (N s), ``dq_plus``
    (5,) = dqe_plus[2:], ``right_toe_velocity`` (2,) = dqe_plus[:2], and the relabelled
    ``q_swapped`` / ``dq_swapped`` ((hR, kR) <-> (hL, kL)).
    """
    q, dq = _q5(q), _dq5(dq)
    De = extended_mass_matrix(q)
    E = extended_swing_toe_jacobian(q)
    K = np.zeros((9, 9))
    K[:7, :7] = De
    K[:7, 7:] = -E.T
    K[7:, :7] = E
    dqe_minus = np.concatenate([[0.0, 0.0], dq])
    rhs = np.concatenate([De @ dqe_minus, [0.0, 0.0]])
    sol = np.linalg.solve(K, rhs)
    dqe_plus, F = sol[:7], sol[7:]
    dq_plus = dqe_plus[2:].copy()
    return {
        "dqe_plus": dqe_plus,
        "impulse": F.copy(),
        "dq_plus": dq_plus,
        "right_toe_velocity": dqe_plus[:2].copy(),
        "q_swapped": swap_legs(q),
        "dq_swapped": swap_legs(dq_plus),
    }
