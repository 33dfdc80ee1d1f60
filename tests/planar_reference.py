"""An independent reference for the tests: a planar biped's dynamics from its URDF, without
Pinocchio and without biped_pin.

The URDF is read with ``xml.etree``. Each link's pose is the product of the joint origins (URDF
``rpy`` = fixed-axis roll, pitch, yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``) and of the joint
rotations about their axes (Rodrigues' formula), from the root link down. The root link is turned
by the pitch about ``pitch_sign * y``, where ``pitch_sign`` is the sign of the first joint's world
axis along y (the stance hip's, as the package defines its pitch). The stance foot (the first of
``feet``) is at the origin of the x-z plane.

With the generic coordinates ``g = [pitch, joints...]`` (joint angles as in the URDF):

* ``D(g) = sum_b m_b Jv_b^T Jv_b + Jw_b^T I_b Jw_b`` with each body's centre-of-mass and
  angular-velocity Jacobians by complex-step differentiation of its pose (exact to round-off);
* ``G(g) = dV/dg`` by complex step of the potential ``V = sum_b m_b g z_b``;
* ``h(g, dg) = C dg + G`` with ``C dg = dD/dt dg - 1/2 d(dg^T D dg)/dg`` from central
  differences of D;
* the impact: the extended model ``qe = [p_x, p_z, g]`` (the stance foot free), the rigid
  inelastic impact ``De (dqe+ - dqe-) = E^T F``, ``E dqe+ = 0`` solved as one linear system.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis rotation: roll about x, then pitch about y, then yaw about z."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def axis_rotation(axis: np.ndarray, angle) -> np.ndarray:
    """Rotation by ``angle`` (real or complex) about the unit vector ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def _floats(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    return np.array([float(v) for v in text.split()] if text is not None else default)


def _origin(element) -> tuple[np.ndarray, np.ndarray]:
    """(xyz, rotation) of an element's <origin> (identity when absent)."""
    origin = element.find("origin")
    if origin is None:
        return np.zeros(3), np.eye(3)
    xyz = _floats(origin.get("xyz"), (0.0, 0.0, 0.0))
    return xyz, rpy_matrix(*_floats(origin.get("rpy"), (0.0, 0.0, 0.0)))


def _skew_vector(W: np.ndarray) -> np.ndarray:
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


class PlanarReference:
    """Rigid-body reference dynamics of a planar biped.

    Args:
        urdf: the URDF text.
        joints: the movable joints in the order of the generic coordinates (stance hip first).
        feet: ``[(link, offset), (link, offset)]``, the stance foot first; offsets [m] in the
            link frame.
        gravity: [m/s^2] along -z.
    """

    def __init__(self, urdf: str, joints, feet, gravity: float = 9.81) -> None:
        root = ET.fromstring(urdf)
        self.inertials = {}
        for link in root.findall("link"):
            inertial = link.find("inertial")
            if inertial is None:
                continue
            xyz, rot = _origin(inertial)
            mass = float(inertial.find("mass").get("value"))
            el = inertial.find("inertia")
            c = {k: float(el.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            inertia = np.array(
                [
                    [c["ixx"], c["ixy"], c["ixz"]],
                    [c["ixy"], c["iyy"], c["iyz"]],
                    [c["ixz"], c["iyz"], c["izz"]],
                ]
            )
            self.inertials[link.get("name")] = (mass, xyz, rot, inertia)
        self.joints = {}
        for joint in root.findall("joint"):
            xyz, rot = _origin(joint)
            axis = joint.find("axis")
            self.joints[joint.get("name")] = {
                "type": joint.get("type"),
                "parent": joint.find("parent").get("link"),
                "child": joint.find("child").get("link"),
                "xyz": xyz,
                "rot": rot,
                "axis": _floats(None if axis is None else axis.get("xyz"), (1.0, 0.0, 0.0)),
            }
        links = [link.get("name") for link in root.findall("link")]
        children = {j["child"] for j in self.joints.values()}
        (self.root,) = (name for name in links if name not in children)
        self.joint_names = list(joints)
        self.feet = [(link, np.asarray(offset, dtype=float)) for link, offset in feet]
        self.gravity = gravity
        self.pitch_sign = float(np.sign(self.world_axis(self.joint_names[0])[1]))

    # ------------------------------------------------------------------------ kinematics
    def _poses(self, g, pitch_sign: float | None = None) -> dict:
        """Each link's (rotation, position) in the root's frame turned by the pitch."""
        sign = self.pitch_sign if pitch_sign is None else pitch_sign
        poses = {self.root: (axis_rotation([0.0, 1.0, 0.0], sign * g[0]), np.zeros(3))}
        todo = list(self.joints.items())
        while todo:
            later = []
            for name, j in todo:
                if j["parent"] not in poses:
                    later.append((name, j))
                    continue
                R, p = poses[j["parent"]]
                turn = np.eye(3)
                if j["type"] != "fixed":
                    turn = axis_rotation(j["axis"], g[1 + self.joint_names.index(name)])
                poses[j["child"]] = (R @ j["rot"] @ turn, p + R @ j["xyz"])
            todo = later
        return poses

    def world_axis(self, joint: str) -> np.ndarray:
        """A joint's axis in the root link's frame at zero angles."""
        j = self.joints[joint]
        R = self._poses(np.zeros(1 + len(self.joint_names)), 1.0)[j["parent"]][0]
        return R @ j["rot"] @ (j["axis"] / np.linalg.norm(j["axis"]))

    def _anchored(self, g):
        """Poses and feet with the stance foot at the origin (x, y and z shifted)."""
        poses = self._poses(g)
        feet = [poses[link][1] + poses[link][0] @ offset for link, offset in self.feet]
        shift = feet[0]
        return {k: (R, p - shift) for k, (R, p) in poses.items()}, [f - shift for f in feet]

    def _bodies(self, g):
        """(mass, centre of mass, rotation, world inertia) of every link with mass properties."""
        poses, feet = self._anchored(g)
        out = []
        for name, (mass, com, rot, inertia) in self.inertials.items():
            R, p = poses[name]
            Ri = R @ rot
            out.append((mass, p + R @ com, R, Ri @ inertia @ Ri.T))
        return out, feet

    def swing_foot(self, g) -> np.ndarray:
        """Swing foot ``[x, z]`` relative to the stance foot."""
        return np.real(self._anchored(np.asarray(g, dtype=float))[1][1][[0, 2]])

    def total_mass(self) -> float:
        return float(sum(m for m, *_ in self.inertials.values()))

    def com(self, g) -> np.ndarray:
        bodies, _ = self._bodies(np.asarray(g, dtype=float))
        return sum(m * c for m, c, _, _ in bodies)[[0, 2]] / self.total_mass()

    # --------------------------------------------------------------------------- dynamics
    @staticmethod
    def _complex_step(f, x, h=1e-30) -> list[np.ndarray]:
        cols = []
        for k in range(len(x)):
            xc = np.array(x, dtype=complex)
            xc[k] += 1j * h
            cols.append(np.imag(f(xc)) / h)
        return cols

    def _mass_matrix(self, flat, bodies, x) -> np.ndarray:
        """sum m Jv^T Jv + Jw^T I Jw with the Jacobians of ``flat`` (12 numbers per body)."""
        cols = self._complex_step(flat, x)
        D = np.zeros((len(x), len(x)))
        for b, (m, _, R, inertia) in enumerate(bodies):
            rows = slice(12 * b, 12 * b + 12)
            Jv = np.array([col[rows][:3] for col in cols]).T
            Jw = np.array([_skew_vector(col[rows][3:].reshape(3, 3) @ R.T) for col in cols]).T
            D += m * Jv.T @ Jv + Jw.T @ inertia @ Jw
        return D, cols

    def D(self, g) -> np.ndarray:
        """Stance-phase mass matrix [kg m^2]."""
        g = np.asarray(g, dtype=float)

        def flat(gc):
            bodies, _ = self._bodies(gc)
            return np.concatenate([np.r_[c, R.ravel()] for _, c, R, _ in bodies])

        return self._mass_matrix(flat, self._bodies(g)[0], g)[0]

    def V(self, g) -> float:
        """Potential energy [J], zero at z = 0 (the stance foot's height)."""
        bodies, _ = self._bodies(g)
        return sum(m * self.gravity * c[2] for m, c, _, _ in bodies)

    def G(self, g) -> np.ndarray:
        """Gravity vector dV/dg [N m]."""
        f = lambda gc: np.array([self.V(gc)])  # noqa: E731
        return np.array(self._complex_step(f, np.asarray(g, dtype=float))).ravel()

    def h(self, g, dg, eps: float = 1e-6) -> np.ndarray:
        """``C(g, dg) dg + G(g)`` [N m]."""
        g, dg = np.asarray(g, dtype=float), np.asarray(dg, dtype=float)
        n = len(g)
        dD = [(self.D(g + eps * e) - self.D(g - eps * e)) / (2 * eps) for e in np.eye(n)]
        Ddot = sum(dD[k] * dg[k] for k in range(n))
        return Ddot @ dg - 0.5 * np.array([dg @ dD[k] @ dg for k in range(n)]) + self.G(g)

    def impact(self, g, dg) -> tuple[np.ndarray, np.ndarray]:
        """Rigid inelastic impact of the swing foot, the stance foot at rest before it.

        Returns:
            ``(dqe_plus, F)``: the extended velocity ``[dp_x, dp_z, dg]`` right after the
            impact (before any relabelling) and the impulse ``[F_T, F_N]`` [N s] on the swing
            foot.
        """
        g, dg = np.asarray(g, dtype=float), np.asarray(dg, dtype=float)
        n = len(g)

        def flat(qe):
            bodies, feet = self._bodies(qe[2:])
            shift = np.array([qe[0], 0.0, qe[1]])
            parts = [np.r_[c + shift, R.ravel()] for _, c, R, _ in bodies]
            return np.concatenate([*parts, (feet[1] + shift)[[0, 2]]])

        qe = np.r_[0.0, 0.0, g]
        De, cols = self._mass_matrix(flat, self._bodies(g)[0], qe)
        E = np.array([col[-2:] for col in cols]).T
        K = np.zeros((n + 4, n + 4))
        K[: n + 2, : n + 2] = De
        K[: n + 2, n + 2 :] = -E.T
        K[n + 2 :, : n + 2] = E
        sol = np.linalg.solve(K, np.r_[De @ np.r_[0.0, 0.0, dg], 0.0, 0.0])
        return sol[: n + 2], sol[n + 2 :]
