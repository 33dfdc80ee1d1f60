"""The stance-phase dynamics of a planar biped as a compiled planar tree, read from Pinocchio.

Every joint of a :class:`~biped_pin.PlanarBiped` turns about the world's y axis, so each body b
of Pinocchio's model keeps a fixed orientation up to one world pitch angle that is affine in the
model's coordinates, ``theta_b = A[b] @ q + a0[b]`` [rad]. A point fixed in a body, seen from
the stance foot, is then a sum of constant vectors each turned by one body's angle:

    p(q) = sum_b Rot(theta_b) V[b],    Rot(t) (x, z) = (x cos t + z sin t, -x sin t + z cos t),

with the vectors V [m] read off the model once, at its neutral configuration (joint
placements and body centres of mass). Its Jacobian and the velocity-product term follow in
closed form (``dRot/dt`` is a quarter turn, ``d2Rot/dt2 = -Rot``), and so do the pinned model's

    D = sum_k m_k J_k^T J_k + I_k A_k^T A_k,    h = sum_k m_k J_k^T (dJ_k/dt dq) + G,

the ground reaction on the stance foot (the total momentum rate plus the weight) and the rigid
impact on the extended model. Only the planar part of each inertia matters (the angular velocity
is along y): ``I_k`` is the body's rotational inertia about its centre of mass and the world's y
axis [kg m^2].

:func:`planar_tree` builds the arrays from a loaded robot and checks them against Pinocchio at
random states (D, h, the ground-reaction map, the feet, the hip and the impact); the compiled
kernels (:func:`stance_terms`, :func:`impact`) take :attr:`PlanarTree.arrays`. They are the
compiled backend's model; Pinocchio stays the loader and the reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._jit import kernel
from ..exceptions import ModelError
from .model import PlanarBiped

__all__ = [
    "CHECK_TOLERANCE",
    "PlanarTree",
    "impact",
    "planar_tree",
    "stance_terms",
    "stance_terms_ws",
    "surface_kernel",
    "swing_state",
    "swing_state_ws",
    "workspace",
]

#: Relative agreement with Pinocchio that :func:`planar_tree` requires at load [-].
CHECK_TOLERANCE = 1e-9
_CHECK_SAMPLES = 5  # random states of the load check


@dataclass(frozen=True, eq=False)
class PlanarTree:
    """A robot's stance-phase model as arrays for the compiled kernels.

    Attributes:
        angle_matrix: A (bodies x nq): world pitch of each body is ``A q + a0`` [rad/rad].
        angle_offset: a0 (bodies,) [rad].
        mass: mass of each body [kg].
        inertia: rotational inertia about the centre of mass and the world's y axis [kg m^2].
        com: (bodies x bodies x 2): body k's centre of mass from the stance foot is
            ``sum_b Rot(theta_b) com[k, b]`` [m].
        swing_foot: (bodies x 2) the same for the swing foot's contact point [m].
        hip: (bodies x 2) the same for the hip (the root link's origin) [m].
        lean: torso lean from upright is ``lean @ q + lean_offset`` [rad].
        lean_offset: [rad].
        input_matrix: B (nq x nu) [-].
        relabel: R (nq x nq) and ``relabel_offset`` r [rad] of the leg swap.
        relabel_offset: (nq,) [rad].
        gravity: [m/s^2].
        total_mass: [kg].
        check_error: the largest relative difference from Pinocchio found at load [-].
    """

    angle_matrix: np.ndarray
    angle_offset: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    com: np.ndarray
    swing_foot: np.ndarray
    hip: np.ndarray
    lean: np.ndarray
    lean_offset: float
    input_matrix: np.ndarray
    relabel: np.ndarray
    relabel_offset: np.ndarray
    gravity: float
    total_mass: float
    check_error: float = math.nan

    @property
    def arrays(self) -> tuple:
        """The tuple the compiled kernels take (fixed order)."""
        return (
            self.angle_matrix,
            self.angle_offset,
            self.mass,
            self.inertia,
            self.com,
            self.swing_foot,
            self.hip,
            self.input_matrix,
            self.relabel,
            self.relabel_offset,
            float(self.gravity),
            float(self.total_mass),
        )

    @property
    def nq(self) -> int:
        """Number of coordinates."""
        return self.angle_matrix.shape[1]


def _xz(vector: np.ndarray) -> np.ndarray:
    return np.array([vector[0], vector[2]], dtype=float)


def _build(biped: PlanarBiped) -> PlanarTree:
    """The arrays of :class:`PlanarTree`, from Pinocchio's model at the neutral configuration."""
    model = pin.Model(biped.model)  # a copy: its data are ours
    data = model.createData()
    n = biped.nq
    # Generic coordinates zero: every body at its neutral pose.
    q0 = biped.pinocchio_configuration(np.zeros(n))
    pin.framesForwardKinematics(model, data, q0)
    bodies = list(range(1, model.njoints))  # joint 1 is the root (x, z, pitch)
    index = {j: k for k, j in enumerate(bodies)}
    nbod = len(bodies)
    # World pitch of each body in generic coordinates: the pitch, then each revolute joint on
    # the chain from the root, each about its own world axis (joint_axis_signs).
    angle_g = np.zeros((nbod, n))
    generic_of_joint = {1: 0}
    for k, name in enumerate(biped.description.joint_names, start=1):
        generic_of_joint[model.getJointId(name)] = k
    for j in bodies:
        row = angle_g[index[j]]
        chain = j
        while chain > 0:
            if chain not in generic_of_joint:
                raise ModelError(f"{biped.source}: joint {model.names[chain]} is not a coordinate")
            g = generic_of_joint[chain]
            row[g] += biped.joint_axis_signs[g]
            chain = model.parents[chain]
    # In the model's coordinates: g = Q (q - p).
    Q, p = biped.chart_matrix, biped.chart_offset
    A = angle_g @ Q
    a0 = -(angle_g @ (Q @ p))
    origin = {j: _xz(data.oMi[j].translation) for j in bodies}

    def vectors(j: int, point: np.ndarray) -> np.ndarray:
        """V (bodies x 2) of a point fixed in body j with neutral world position ``point``."""
        V = np.zeros((nbod, 2))
        V[index[j]] = point - origin[j]
        chain = j
        while model.parents[chain] > 0:
            parent = model.parents[chain]
            V[index[parent]] += origin[chain] - origin[parent]
            chain = parent
        return V

    def frame_vectors(fid: int) -> np.ndarray:
        frame = model.frames[fid]
        return vectors(frame.parentJoint, _xz(data.oMf[fid].translation))

    stance = frame_vectors(biped.frame_index("stance_foot"))
    mass = np.array([model.inertias[j].mass for j in bodies], dtype=float)
    inertia = np.empty(nbod)
    com = np.empty((nbod, nbod, 2))
    for j in bodies:
        k = index[j]
        body = model.inertias[j]
        R0 = data.oMi[j].rotation
        world_inertia = R0 @ body.inertia @ R0.T
        inertia[k] = world_inertia[1, 1]
        centre = data.oMi[j].act(body.lever)
        com[k] = vectors(j, _xz(centre)) - stance
    swing = frame_vectors(biped.frame_index("swing_foot")) - stance
    hip = frame_vectors(biped.frame_index("hip")) - stance
    # Each motor's rotor as one more body: no mass, its reflected inertia N^2 I_rotor turning
    # with its joint's angle (the kinetic energy N^2 I_rotor dq_j^2 / 2 of the armature).
    rotors = biped.motors or ()
    if rotors:
        r = len(rotors)
        rows = np.zeros((r, n))
        for i, motor in enumerate(rotors):
            rows[i, 1 + biped.description.joint_names.index(motor.joint)] = 1.0
        angle_g = np.vstack([angle_g, rows])
        mass = np.r_[mass, np.zeros(r)]
        inertia = np.r_[inertia, [m.armature for m in rotors]]
        com = np.pad(com, ((0, r), (0, r), (0, 0)))
        swing = np.pad(swing, ((0, r), (0, 0)))
        hip = np.pad(hip, ((0, r), (0, 0)))
        A = angle_g @ Q
        a0 = -(angle_g @ (Q @ p))
    # Torso lean: pitch plus the joints between the root and the torso (PlanarBiped._torso_lean).
    lean_g = np.zeros(n)
    lean_g[0] = biped.joint_axis_signs[0]
    chain = biped.torso_chain
    lean_g[chain] = biped.joint_axis_signs[chain]
    lean = lean_g @ Q
    return PlanarTree(
        angle_matrix=np.ascontiguousarray(A),
        angle_offset=np.ascontiguousarray(a0),
        mass=mass,
        inertia=inertia,
        com=np.ascontiguousarray(com),
        swing_foot=np.ascontiguousarray(swing),
        hip=np.ascontiguousarray(hip),
        lean=np.ascontiguousarray(lean),
        lean_offset=float(-(lean_g @ (Q @ p))),
        input_matrix=np.ascontiguousarray(biped.input_matrix),
        relabel=np.ascontiguousarray(biped.relabel_matrix),
        relabel_offset=np.ascontiguousarray(biped.relabel_offset),
        gravity=float(biped.gravity),
        total_mass=float(biped.total_mass),
    )


def planar_tree(biped: PlanarBiped) -> PlanarTree:
    """The compiled backend's model of ``biped``, checked against Pinocchio.

    The check compares D, h, the ground-reaction map, the swing foot, the hip and the impact
    (post-impact state and impulse) with the robot's Pinocchio model at a few random states.
    The result is cached on the robot (a robot's model does not change after loading).

    Raises:
        ModelError: when the planar tree differs from Pinocchio by more than
            :data:`CHECK_TOLERANCE` (relative): the robot is not a planar tree the kernels can
            represent.
    """
    if not isinstance(biped, PlanarBiped):
        raise ModelError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    cached = biped.__dict__.get("_planar_tree")
    if cached is not None:
        return cached
    tree = _build(biped)
    error, what = _check(biped, tree)
    if not error <= CHECK_TOLERANCE:
        raise ModelError(
            f"{biped.source}: the compiled planar model differs from Pinocchio's: {what} "
            f"(relative {error:.3g} > {CHECK_TOLERANCE:g}); use backend='pinocchio'"
        )
    tree = PlanarTree(**{**tree.__dict__, "check_error": error})
    biped.__dict__["_planar_tree"] = tree
    return tree


def _check(biped: PlanarBiped, tree: PlanarTree) -> tuple[float, str]:
    """Largest relative difference from Pinocchio, and where it is."""
    rng = np.random.default_rng(1)
    n = biped.nq
    arrays = tree.arrays
    worst = (-1.0, "")
    D = np.empty((n, n))
    h = np.empty(n)
    W = np.empty((2, n))
    w = np.empty(2)
    for _ in range(_CHECK_SAMPLES):
        q = biped.standing_configuration() + rng.uniform(-0.5, 0.5, n)
        dq = rng.uniform(-2.0, 2.0, n)
        ref = biped.stance_dynamics(q, dq)
        stance_terms(arrays, q, dq, D, h, W, w)
        foot = np.empty(5)
        swing_state(arrays, q, dq, foot)
        ref_foot = np.array(biped.swing_foot_state(q, dq))
        x_plus, impulse, _, _ = impact(arrays, np.concatenate([q, dq]))
        ref_impact = biped.impact_map(np.concatenate([q, dq]))
        for name, ours, theirs in (
            ("D", D, ref.D),
            ("h", h, ref.h),
            ("the ground-reaction matrix", W, ref.grf_matrix),
            ("the ground-reaction bias", w, ref.grf_bias),
            ("the swing foot and hip", foot, ref_foot),
            ("the post-impact state", x_plus, ref_impact.x_plus),
            ("the impact impulse", impulse, ref_impact.impulse),
        ):
            scale = max(1.0, float(np.abs(theirs).max()))
            rel = float(np.abs(ours - theirs).max()) / scale
            if not rel <= worst[0]:
                worst = (rel, name)
    return worst


# --------------------------------------------------------------------------- compiled kernels
_JIT = {"nogil": True, "fastmath": False, "error_model": "numpy"}


@kernel(**_JIT)
def workspace(n_bodies, n):
    """Scratch arrays of the kernels below (allocated once per walk, not per sample)."""
    return (
        np.empty(n_bodies),
        np.empty(n_bodies),
        np.empty(n_bodies),
        np.empty(2),
        np.empty(2),
        np.empty((2, n)),
    )


@kernel(**_JIT, inline="always")
def _points(arrays, q, dq, c, s, om):
    """Per body: cos and sin of its world pitch and its pitch rate (internal)."""
    A, a0 = arrays[0], arrays[1]
    nbod, n = A.shape
    for b in range(nbod):
        th = a0[b]
        w = 0.0
        for i in range(n):
            th += A[b, i] * q[i]
            w += A[b, i] * dq[i]
        c[b] = math.cos(th)
        s[b] = math.sin(th)
        om[b] = w


@kernel(**_JIT, inline="always")
def _point(V, A, c, s, om, pos, J, drift):
    """Position, Jacobian (2 x n) and velocity-product term of a point with vectors V."""
    nbod, n = A.shape
    pos[0] = 0.0
    pos[1] = 0.0
    drift[0] = 0.0
    drift[1] = 0.0
    for i in range(n):
        J[0, i] = 0.0
        J[1, i] = 0.0
    for b in range(nbod):
        vx, vz = V[b, 0], V[b, 1]
        if vx == 0.0 and vz == 0.0:
            continue
        rx = c[b] * vx + s[b] * vz
        rz = -s[b] * vx + c[b] * vz
        pos[0] += rx
        pos[1] += rz
        # d Rot/d theta v: (-s vx + c vz, -c vx - s vz) = (rz, -rx)
        for i in range(n):
            a = A[b, i]
            if a != 0.0:
                J[0, i] += rz * a
                J[1, i] -= rx * a
        w2 = om[b] * om[b]
        drift[0] -= rx * w2
        drift[1] -= rz * w2


@kernel(**_JIT)
def stance_terms(arrays, q, dq, D, h, W, w):
    """D, h, the ground-reaction matrix W and bias w at (q, dq), written into the given arrays.

    ``D ddq + h = B u`` and the ground reaction on the stance foot is ``W ddq + w`` [N].
    """
    stance_terms_ws(arrays, q, dq, D, h, W, w, workspace(arrays[0].shape[0], arrays[0].shape[1]))


@kernel(**_JIT, inline="always")
def stance_terms_ws(arrays, q, dq, D, h, W, w, ws):
    """:func:`stance_terms` with scratch arrays from :func:`workspace`."""
    A, mass, inertia, com = arrays[0], arrays[2], arrays[3], arrays[4]
    gravity, total = arrays[10], arrays[11]
    nbod, n = A.shape
    c, s, om, pos, drift, J = ws
    _points(arrays, q, dq, c, s, om)
    for i in range(n):
        h[i] = 0.0
        W[0, i] = 0.0
        W[1, i] = 0.0
        for j in range(n):
            D[i, j] = 0.0
    w[0] = 0.0
    w[1] = total * gravity
    for k in range(nbod):
        m = mass[k]
        inert = inertia[k]
        if m != 0.0:
            _point(com[k], A, c, s, om, pos, J, drift)
            for i in range(n):
                jx, jz = J[0, i], J[1, i]
                W[0, i] += m * jx
                W[1, i] += m * jz
                h[i] += m * (jx * drift[0] + jz * (drift[1] + gravity))
                for j in range(i, n):
                    D[i, j] += m * (jx * J[0, j] + jz * J[1, j])
            w[0] += m * drift[0]
            w[1] += m * drift[1]
        if inert != 0.0:
            for i in range(n):
                ai = A[k, i]
                if ai != 0.0:
                    for j in range(i, n):
                        D[i, j] += inert * ai * A[k, j]
    for i in range(n):
        for j in range(i + 1, n):
            D[j, i] = D[i, j]


@kernel(**_JIT)
def swing_state(arrays, q, dq, out):
    """(swing foot x, z, dz/dt, hip z, hip x) from the stance foot [m, m/s] into ``out``."""
    swing_state_ws(arrays, q, dq, out, workspace(arrays[0].shape[0], arrays[0].shape[1]))


@kernel(**_JIT, inline="always")
def swing_state_ws(arrays, q, dq, out, ws):
    """:func:`swing_state` with scratch arrays from :func:`workspace`."""
    A, swing, hip = arrays[0], arrays[5], arrays[6]
    n = A.shape[1]
    c, s, om, pos, drift, J = ws
    _points(arrays, q, dq, c, s, om)
    _point(swing, A, c, s, om, pos, J, drift)
    vz = 0.0
    for i in range(n):
        vz += J[1, i] * dq[i]
    out[0] = pos[0]
    out[1] = pos[1]
    out[2] = vz
    _point(hip, A, c, s, om, pos, J, drift)
    out[3] = pos[1]
    out[4] = pos[0]


@kernel(**_JIT)
def impact(arrays, x_minus):
    """Rigid inelastic impact of the swing foot on the extended model, then the leg swap.

    Returns ``(x_plus, impulse [F_T, F_N] [N s], new swing foot velocity [m/s], dqe_plus)``
    as :meth:`~biped_pin.PlanarBiped.impact_map` defines them.
    """
    A, swing, R, r = arrays[0], arrays[5], arrays[8], arrays[9]
    total = arrays[11]
    n = A.shape[1]
    q = x_minus[:n]
    dq = x_minus[n:]
    D = np.empty((n, n))
    h = np.empty(n)
    W = np.empty((2, n))
    w = np.empty(2)
    ws = workspace(A.shape[0], n)
    stance_terms_ws(arrays, q, dq, D, h, W, w, ws)
    c, s, om, pos, drift, _ = ws
    E = np.empty((2, n))
    _point(swing, A, c, s, om, pos, E, drift)
    ne = n + 2
    De = np.zeros((ne, ne))
    De[0, 0] = total
    De[1, 1] = total
    for i in range(n):
        De[0, 2 + i] = W[0, i]
        De[1, 2 + i] = W[1, i]
        De[2 + i, 0] = W[0, i]
        De[2 + i, 1] = W[1, i]
        for j in range(n):
            De[2 + i, 2 + j] = D[i, j]
    Ee = np.zeros((2, ne))
    Ee[0, 0] = 1.0
    Ee[1, 1] = 1.0
    for i in range(n):
        Ee[0, 2 + i] = E[0, i]
        Ee[1, 2 + i] = E[1, i]
    # dqe+ = dqe- + De^-1 Ee^T F with Ee dqe+ = 0: (Ee De^-1 Ee^T) F = -Ee dqe-.
    Y = np.linalg.solve(De, np.ascontiguousarray(Ee.T))  # ne x 2
    S = Ee @ Y
    dqe = np.zeros(ne)
    for i in range(n):
        dqe[2 + i] = dq[i]
    rhs = -(Ee @ dqe)
    F = np.linalg.solve(S, rhs)
    dqe_plus = dqe + Y @ F
    x_plus = np.empty(2 * n)
    for i in range(n):
        a = r[i]
        b = 0.0
        for j in range(n):
            a += R[i, j] * q[j]
            b += R[i, j] * dqe_plus[2 + j]
        x_plus[i] = a
        x_plus[n + i] = b
    return x_plus, F, dqe_plus[:2].copy(), dqe_plus


@kernel(**_JIT)
def surface_kernel(arrays, Q, DQ, D, h_rest, h_moving, W, w_rest, w_moving, foot):
    """At each row of Q: D, h at rest and moving at DQ, the ground-reaction map at rest and
    moving, and the swing foot's position (the zero dynamics' node terms), into the arrays."""
    n_nodes, n = Q.shape
    ws = workspace(arrays[0].shape[0], n)
    zero = np.zeros(n)
    Dm = np.empty((n, n))
    Wm = np.empty((2, n))
    out = np.empty(5)
    for i in range(n_nodes):
        q = Q[i]
        stance_terms_ws(arrays, q, zero, D[i], h_rest[i], W[i], w_rest[i], ws)
        stance_terms_ws(arrays, q, DQ[i], Dm, h_moving[i], Wm, w_moving[i], ws)
        swing_state_ws(arrays, q, zero, out, ws)
        foot[i, 0] = out[0]
        foot[i, 1] = out[1]
