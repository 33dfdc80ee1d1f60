"""An independent symbolic model of the 3-link biped, derived with sympy from the report.

Written from the report's position vectors and Lagrangian (equations 1-25, with equation 3 read
as the leg midpoint, as the seed README says) and the extended model of equations 26-32. It does
not import biped_pin: the tests compare the package (Pinocchio) against it, and the dynamics
benchmark times it as the lambdified baseline.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp


@dataclass(frozen=True)
class SymbolicBiped:
    """Lambdified functions of the symbolic model (numpy in, numpy out)."""

    D: Callable[..., np.ndarray]  # D(q1, q2, q3)
    C: Callable[..., np.ndarray]  # C(q1, q2, q3, dq1, dq2, dq3)
    G: Callable[..., np.ndarray]  # G(q1, q2, q3)
    positions: Callable[..., np.ndarray]  # rows: hip, torso, swing foot, com; each [x, z]
    De: Callable[..., np.ndarray]  # De(q1, q2, q3) of qe = [q, p_h, p_v]
    E: Callable[..., np.ndarray]  # E(q1, q2, q3), swing-foot Jacobian w.r.t. qe
    forward_dynamics: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    masses: tuple[float, float, float, float]  # m (stance leg), m (swing leg), Mh, Mt
    mass_points: Callable[..., np.ndarray]  # rows: p_m1, p_m2, p_Mh, p_Mt, each [x, z]
    mass_jacobians: Callable[..., np.ndarray]  # (4, 2, 5): d p_i / d qe, qe = [q, p_h, p_v]
    expressions: dict


@functools.lru_cache(maxsize=4)
def derive(
    m: float = 5.0,
    Mh: float = 15.0,
    Mt: float = 10.0,
    r: float = 1.0,
    l: float = 0.5,
    g: float = 9.81,
) -> SymbolicBiped:
    """Derive D, C, G, positions and the extended model for the given parameters."""
    q1, q2, q3, dq1, dq2, dq3 = sp.symbols("q1 q2 q3 dq1 dq2 dq3", real=True)
    ph, pv, dph, dpv = sp.symbols("p_h p_v dp_h dp_v", real=True)
    q = sp.Matrix([q1, q2, q3])
    dq = sp.Matrix([dq1, dq2, dq3])

    def positions(offset: sp.Matrix) -> dict:
        # Equations 1-6 (stance foot at `offset`).
        p_Mh = offset + sp.Matrix([r * sp.sin(-q1), r * sp.cos(-q1)])
        p_Mt = p_Mh + sp.Matrix([l * sp.sin(-q1 + sp.pi - q3), l * sp.cos(-q1 + sp.pi - q3)])
        p_m1 = offset + sp.Rational(1, 2) * (p_Mh - offset)  # eq. 3 as the leg midpoint
        p_m2 = p_Mh + r / 2 * sp.Matrix([sp.sin(q2 + q1), -sp.cos(q2 + q1)])
        P2 = p_Mh + sp.Matrix([r * sp.sin(q2 + q1), -r * sp.cos(q2 + q1)])
        p_cm = (m * p_m1 + m * p_m2 + Mh * p_Mh + Mt * p_Mt) / (2 * m + Mh + Mt)
        return {"Mh": p_Mh, "Mt": p_Mt, "m1": p_m1, "m2": p_m2, "P2": P2, "cm": p_cm}

    def lagrangian(pos: dict, coords: sp.Matrix, vel: sp.Matrix):
        # Equations 7-21: point-mass kinetic and potential energy.
        def speed2(p):
            v = p.jacobian(coords) * vel
            return (v.T * v)[0]

        K = sp.Rational(1, 2) * (
            Mh * speed2(pos["Mh"])
            + Mt * speed2(pos["Mt"])
            + m * speed2(pos["m1"])
            + m * speed2(pos["m2"])
        )
        V = g * (Mh * pos["Mh"][1] + Mt * pos["Mt"][1] + m * pos["m1"][1] + m * pos["m2"][1])
        return K, V

    pos = positions(sp.Matrix([0, 0]))
    K, V = lagrangian(pos, q, dq)
    D = sp.hessian(K, dq)  # eq. 22
    n = 3
    C = sp.zeros(n, n)
    for k in range(n):  # eq. 23, Christoffel symbols
        for j in range(n):
            C[k, j] = sum(
                sp.Rational(1, 2)
                * (sp.diff(D[k, j], q[i]) + sp.diff(D[k, i], q[j]) - sp.diff(D[i, j], q[k]))
                * dq[i]
                for i in range(n)
            )
    G = sp.Matrix([V]).jacobian(q).T  # eq. 24

    qe = sp.Matrix([q1, q2, q3, ph, pv])  # eq. 27
    dqe = sp.Matrix([dq1, dq2, dq3, dph, dpv])
    pos_e = positions(sp.Matrix([ph, pv]))
    Ke, _ = lagrangian(pos_e, qe, dqe)
    De = sp.hessian(Ke, dqe)  # eq. 31 (independent of p_h, p_v)
    E = pos_e["P2"].jacobian(qe)  # eq. 32

    args_q = (q1, q2, q3)
    args_x = (q1, q2, q3, dq1, dq2, dq3)
    D_f = sp.lambdify(args_q, D, "numpy", cse=True)
    C_f = sp.lambdify(args_x, C, "numpy", cse=True)
    G_f = sp.lambdify(args_q, G, "numpy", cse=True)
    P_f = sp.lambdify(
        args_q,
        sp.Matrix.vstack(pos["Mh"].T, pos["Mt"].T, pos["P2"].T, pos["cm"].T),
        "numpy",
        cse=True,
    )
    De_f = sp.lambdify(args_q, De, "numpy", cse=True)
    E_f = sp.lambdify(args_q, E.subs({ph: 0, pv: 0}), "numpy", cse=True)
    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])  # eq. 25
    names = ("m1", "m2", "Mh", "Mt")
    pts = sp.Matrix.vstack(*[pos[k].T for k in names])
    jac = [pos_e[k].jacobian(qe).subs({ph: 0, pv: 0}) for k in names]
    pts_f = sp.lambdify(args_q, pts, "numpy", cse=True)
    jac_f = sp.lambdify(args_q, jac, "numpy", cse=True)

    def forward_dynamics(qv: np.ndarray, dqv: np.ndarray, u: np.ndarray) -> np.ndarray:
        Dm = np.asarray(D_f(*qv), dtype=float)
        Cm = np.asarray(C_f(*qv, *dqv), dtype=float)
        Gv = np.asarray(G_f(*qv), dtype=float).ravel()
        return np.linalg.solve(Dm, B @ u - Cm @ dqv - Gv)

    return SymbolicBiped(
        D=lambda *a: np.asarray(D_f(*a), dtype=float),
        C=lambda *a: np.asarray(C_f(*a), dtype=float),
        G=lambda *a: np.asarray(G_f(*a), dtype=float).ravel(),
        positions=lambda *a: np.asarray(P_f(*a), dtype=float),
        De=lambda *a: np.asarray(De_f(*a), dtype=float),
        E=lambda *a: np.asarray(E_f(*a), dtype=float),
        forward_dynamics=forward_dynamics,
        masses=(m, m, Mh, Mt),
        mass_points=lambda *a: np.asarray(pts_f(*a), dtype=float),
        mass_jacobians=lambda *a: np.asarray(jac_f(*a), dtype=float),
        expressions={"D": D, "C": C, "G": G, "De": De, "E": E, "K": K, "V": V},
    )


def impact_kkt(
    sym: SymbolicBiped, x_minus: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve the 7x7 impact KKT system of the extended model directly.

    ``[[De, -E^T], [E, 0]] [dqe+; F] = [De dqe-; 0]`` with ``dqe- = [dq-, 0, 0]``.

    Returns:
        ``(dqe_plus, F, x_plus)``: extended post-impact velocity in the report's order
        ``[dq, dp_h, dp_v]``, the impulse ``[F_T, F_N]`` and the relabelled post-impact state.
    """
    q, dq = x_minus[:3], x_minus[3:]
    De = sym.De(*q)
    E = sym.E(*q)
    K = np.zeros((7, 7))
    K[:5, :5] = De
    K[:5, 5:] = -E.T
    K[5:, :5] = E
    rhs = np.zeros(7)
    rhs[:5] = De @ np.concatenate([dq, [0.0, 0.0]])
    sol = np.linalg.solve(K, rhs)
    dqe_plus, F = sol[:5], sol[5:]
    R = np.array([[1.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, -1.0, 1.0]])
    x_plus = np.concatenate([R @ q, R @ dqe_plus[:3]])
    return dqe_plus, F, x_plus
