"""Dynamics and kinematics of the pinned 3-link biped against independent references.

References used here, none of which goes through the code under test:

* the point-mass positions of CONVENTIONS.md, written out below (``conv_masses``), and their
  velocities by complex-step differentiation (exact to rounding, no step-size trade-off);
* central finite differences of the package's own functions (for identities such as
  ``G = dV/dq``, ``J = dp/dq`` and the skew symmetry of ``dD/dt - 2C``);
* conservation laws along trajectories integrated with scipy;
* the closed-form double pendulum for the generic Pinocchio layer.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from biped_pin import BipedParameters, ThreeLinkBiped

N_STATES = 100
SEED = 20240611


# ---------------------------------------------------------------------------------- helpers
# The default biped comes from the session fixture ``biped`` of conftest.py.
@pytest.fixture(scope="module")
def other_biped() -> ThreeLinkBiped:
    """A biped with parameters unlike the defaults, so that no default value hides a bug."""
    return ThreeLinkBiped.from_parameters(
        BipedParameters(
            leg_mass=3.0, hip_mass=12.0, torso_mass=7.0, leg_length=0.8, torso_length=0.4
        )
    )


def random_states(n: int = N_STATES, seed: int = SEED) -> list[tuple[np.ndarray, np.ndarray]]:
    """States in the ranges of a walking gait (q3 around pi: torso up)."""
    rng = np.random.default_rng(seed)
    low = np.array([-0.6, -1.2, 2.0])
    high = np.array([0.6, 1.2, 4.2])
    qs = rng.uniform(low, high, size=(n, 3))
    dqs = rng.uniform(-3.0, 3.0, size=(n, 3))
    return list(zip(qs, dqs, strict=True))


STATES = random_states()


def conv_masses(q: np.ndarray, p: BipedParameters) -> list[tuple[float, np.ndarray]]:
    """(mass, [x, z]) of every point mass, straight from the formulas of CONVENTIONS.md.

    Works for complex ``q`` too (used for complex-step derivatives).
    """
    q1, q2, q3 = q
    r, lt = p.leg_length, p.torso_length  # r and l of CONVENTIONS.md
    hip = np.array([-r * np.sin(q1), r * np.cos(q1)])
    swing_dir = np.array([np.sin(q1 + q2), -np.cos(q1 + q2)])
    torso_dir = np.array([np.sin(q1 + q3), -np.cos(q1 + q3)])
    return [
        (p.leg_mass, hip / 2.0),  # stance leg: midpoint between the stance foot and the hip
        (p.hip_mass, hip),
        (p.leg_mass, hip + (r / 2.0) * swing_dir),  # swing leg midpoint
        (p.torso_mass, hip + lt * torso_dir),
    ]


def conv_swing_foot(q: np.ndarray, p: BipedParameters) -> np.ndarray:
    q1, q2, _ = q
    r = p.leg_length
    return np.array([-r * np.sin(q1), r * np.cos(q1)]) + r * np.array(
        [np.sin(q1 + q2), -np.cos(q1 + q2)]
    )


def complex_step_jacobians(q: np.ndarray, p: BipedParameters) -> list[tuple[float, np.ndarray]]:
    """(mass, 2x3 Jacobian of its position) for every point mass, by complex step (h = 1e-30)."""
    h = 1e-30
    cols = [conv_masses(q + 1j * h * e, p) for e in np.eye(3)]
    out = []
    for k, (mass, _) in enumerate(conv_masses(q, p)):
        J = np.column_stack([cols[j][k][1].imag / h for j in range(3)])
        out.append((mass, J))
    return out


# ------------------------------------------------------------------------------ mass matrix
def test_mass_matrix_symmetric_positive_definite(biped):
    for q, _ in STATES:
        D = biped.mass_matrix(q)
        assert D.shape == (3, 3)
        np.testing.assert_allclose(D, D.T, rtol=0, atol=1e-12)
        # Cholesky fails on a matrix that is not positive definite.
        np.linalg.cholesky(D)
        assert np.linalg.eigvalsh(D).min() > 0.0


@pytest.mark.parametrize("which", ["biped", "other_biped"])
def test_mass_matrix_equals_point_mass_jacobians(which, request):
    """D = sum_i m_i J_i^T J_i for point masses (no rotational inertia, CONVENTIONS.md)."""
    model = request.getfixturevalue(which)
    for q, _ in STATES[:30]:
        D_ref = sum(m * J.T @ J for m, J in complex_step_jacobians(q, model.params))
        np.testing.assert_allclose(model.mass_matrix(q), D_ref, rtol=0, atol=1e-11)


def test_kinetic_energy(biped):
    """T = dq^T D dq / 2, and equal to sum_i m_i |v_i|^2 / 2 with the CONVENTIONS.md velocities."""
    h = 1e-30
    for q, dq in STATES:
        T = biped.kinetic_energy(q, dq)
        D = biped.mass_matrix(q)
        np.testing.assert_allclose(T, 0.5 * dq @ D @ dq, rtol=1e-12, atol=1e-12)
        # Velocity of each mass: directional derivative along dq by complex step.
        moving = conv_masses(q + 1j * h * dq, biped.params)
        T_ref = sum(0.5 * m * np.sum((p.imag / h) ** 2) for m, p in moving)
        np.testing.assert_allclose(T, T_ref, rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------- Coriolis and gravity
def _dD_dt(biped, q, dq, h=1e-6):
    return (biped.mass_matrix(q + h * dq) - biped.mass_matrix(q - h * dq)) / (2.0 * h)


def test_dD_minus_2C_is_skew_symmetric(biped):
    """dD/dt - 2C skew-symmetric (the property of the Christoffel form, CONVENTIONS.md).

    Error budget of the central difference with h = 1e-6: truncation h^2/6 |d^3D/dt^3| < 1e-10,
    rounding eps |D| / h ~ 2.2e-16 * 40 / 1e-6 ~ 1e-8 (observed worst 2.5e-8 over the 100
    states). A tolerance of 1e-7 sits just above the rounding; a non-Christoffel C with the same
    C dq is off by O(1) (next test).
    """
    worst = 0.0
    for q, dq in STATES:
        N = _dD_dt(biped, q, dq) - 2.0 * biped.coriolis_matrix(q, dq)
        worst = max(worst, np.abs(N + N.T).max())
        np.testing.assert_allclose(N, -N.T, rtol=0, atol=1e-7)
    assert worst < 1e-7


def _dD_dq(biped, q, h=1e-5):
    """dD[i, k, j] = dD_kj / dq_i by central differences."""
    return np.array(
        [(biped.mass_matrix(q + h * e) - biped.mass_matrix(q - h * e)) / (2 * h) for e in np.eye(3)]
    )


def test_skew_test_detects_a_wrong_coriolis_matrix(biped):
    """The skew check has teeth: C' = dD/dt - M/2 with M_kj = sum_i dD_ij/dq_k dq_i gives the
    same C' dq as the Christoffel C (both are the Coriolis vector of Lagrange's equations) but
    dD/dt - 2C' is not skew-symmetric. (C^T would not do: dD/dt = C + C^T makes it pass too.)"""
    q, dq = STATES[0]
    dD = _dD_dq(biped, q)
    dD_dt = np.einsum("ikj,i->kj", dD, dq)
    M = np.einsum("kij,i->kj", dD, dq)
    C_wrong = dD_dt - 0.5 * M
    np.testing.assert_allclose(C_wrong @ dq, biped.coriolis_matrix(q, dq) @ dq, atol=1e-7)
    N = dD_dt - 2.0 * C_wrong
    assert np.abs(N + N.T).max() > 1e-1


def test_coriolis_matrix_is_christoffel(biped):
    """C_kj = sum_i c_ijk dq_i, c_ijk = (dD_kj/dq_i + dD_ki/dq_j - dD_ij/dq_k) / 2.

    dD/dq_i by central differences with h = 1e-5 (rounding eps |D| / h ~ 1e-9, truncation
    h^2/6 |D'''| ~ 1e-9 per entry; observed worst 2e-9 after the sum over i, |dq| <= 3).
    """
    for q, dq in STATES[:40]:
        dD = _dD_dq(biped, q)  # dD[i, k, j] = dD_kj / dq_i
        # c[i, k, j] = (dD[i, k, j] + dD[j, k, i] - dD[k, i, j]) / 2
        c = 0.5 * (dD + np.einsum("jki->ikj", dD) - np.einsum("kij->ikj", dD))
        C_ref = np.einsum("ikj,i->kj", c, dq)
        np.testing.assert_allclose(biped.coriolis_matrix(q, dq), C_ref, rtol=0, atol=2e-8)


def test_nonlinear_effects_equal_C_dq_plus_G(biped):
    for q, dq in STATES:
        ref = biped.coriolis_matrix(q, dq) @ dq + biped.gravity_vector(q)
        np.testing.assert_allclose(biped.nonlinear_effects(q, dq), ref, rtol=1e-12, atol=1e-9)


def test_nonlinear_effects_at_rest_equal_gravity(biped):
    for q, _ in STATES[:20]:
        np.testing.assert_allclose(
            biped.nonlinear_effects(q, np.zeros(3)), biped.gravity_vector(q), rtol=0, atol=1e-12
        )


def test_gravity_is_gradient_of_potential_energy(biped):
    """G = dV/dq by central differences (h = 1e-5: rounding eps V / h ~ 1e-8 with V ~ 350 J,
    truncation h^2/6 |V'''| ~ 1e-8; observed worst 8e-9)."""
    h = 1e-5
    for q, _ in STATES:
        grad = np.array(
            [
                (biped.potential_energy(q + h * e) - biped.potential_energy(q - h * e)) / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(biped.gravity_vector(q), grad, rtol=0, atol=1e-7)


@pytest.mark.parametrize("which", ["biped", "other_biped"])
def test_potential_energy_and_gravity_closed_form(which, request):
    """V = g sum_i m_i z_i with z from CONVENTIONS.md (ground at z = 0); G = dV/dq by complex
    step on that closed form."""
    model = request.getfixturevalue(which)
    p = model.params
    for q, _ in STATES[:30]:
        V_ref = p.gravity * sum(m * pos[1] for m, pos in conv_masses(q, p))
        np.testing.assert_allclose(model.potential_energy(q), V_ref, rtol=1e-12, atol=1e-10)
        G_ref = p.gravity * sum(m * J[1, :] for m, J in complex_step_jacobians(q, p))
        np.testing.assert_allclose(model.gravity_vector(q), G_ref, rtol=0, atol=1e-10)


# --------------------------------------------------------------------------- forward dynamics
def test_input_matrix(biped):
    B = biped.input_matrix
    assert B.shape == (3, 2)
    np.testing.assert_array_equal(B, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])


def test_forward_dynamics_solves_equations_of_motion(biped):
    rng = np.random.default_rng(SEED + 1)
    B = biped.input_matrix
    for q, dq in STATES:
        u = rng.uniform(-50.0, 50.0, size=2)
        ddq = biped.forward_dynamics(q, dq, u)
        lhs = biped.mass_matrix(q) @ ddq + biped.coriolis_matrix(q, dq) @ dq
        lhs += biped.gravity_vector(q)
        np.testing.assert_allclose(lhs, B @ u, rtol=0, atol=1e-9)


def test_forward_dynamics_torque_enters_joints_q2_and_q3(biped):
    """ddq(u) - ddq(0) = D^-1 B u: the first torque acts on q2, the second on q3."""
    q, dq = STATES[3]
    D = biped.mass_matrix(q)
    base = biped.forward_dynamics(q, dq, [0.0, 0.0])
    for k, col in enumerate(np.eye(2)):
        diff = biped.forward_dynamics(q, dq, 10.0 * col) - base
        np.testing.assert_allclose(D @ diff, 10.0 * np.eye(3)[:, k + 1], rtol=0, atol=1e-10)


def _integrate(biped, x0, u, t_end=2.0):
    u = np.asarray(u, dtype=float)

    def rhs(_t, x):
        return np.concatenate([x[3:], biped.forward_dynamics(x[:3], x[3:], u)])

    sol = solve_ivp(rhs, (0.0, t_end), x0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert sol.success, sol.message
    return sol


ENERGY_STATES = [
    [0.1, -0.2, 3.0, -0.5, 0.3, 0.2],  # standing-ish
    [-0.3, 0.6, 2.5, 1.0, -2.0, 0.5],
    [0.5, -1.0, 4.0, -2.0, 3.0, -1.0],
]


@pytest.mark.parametrize("x0", ENERGY_STATES)
def test_energy_conserved_without_torque(biped, x0):
    sol = _integrate(biped, np.array(x0), [0.0, 0.0])
    energy = np.array([biped.total_energy(x) for x in sol.y.T])
    drift = np.abs(energy - energy[0]).max() / abs(energy[0])
    assert drift < 1e-8
    # The robot really moved (it falls: no ground in the swing-phase model).
    assert np.abs(sol.y[:3, -1] - sol.y[:3, 0]).max() > 1.0


def test_energy_change_equals_work_of_constant_torque(biped):
    """dE/dt = dq^T B u, so with constant u: E(T) - E(0) = u . (q_{2,3}(T) - q_{2,3}(0))."""
    u = np.array([4.0, -3.0])
    x0 = np.array(ENERGY_STATES[0])
    sol = _integrate(biped, x0, u, t_end=1.0)
    xT = sol.y[:, -1]
    work = u @ (xT[1:3] - x0[1:3])
    delta_e = biped.total_energy(xT) - biped.total_energy(x0)
    assert abs(work) > 1.0  # the check is not trivially 0 = 0
    np.testing.assert_allclose(delta_e, work, rtol=0, atol=1e-8 * biped.total_energy(x0))


# ------------------------------------------------------------------------------- kinematics
@pytest.mark.parametrize("which", ["biped", "other_biped"])
def test_positions_match_conventions(which, request):
    model = request.getfixturevalue(which)
    p = model.params
    for q, _ in STATES:
        masses = conv_masses(q, p)
        np.testing.assert_allclose(model.hip_position(q), masses[1][1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.torso_position(q), masses[3][1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            model.swing_foot_position(q), conv_swing_foot(q, p), rtol=0, atol=1e-12
        )


def test_swing_foot_jacobian_finite_differences(biped):
    """Central differences with h = 1e-6: rounding eps r / h ~ 2e-10, truncation ~1e-13."""
    h = 1e-6
    for q, dq in STATES:
        J = biped.swing_foot_jacobian(q)
        assert J.shape == (2, 3)
        J_fd = np.column_stack(
            [
                (biped.swing_foot_position(q + h * e) - biped.swing_foot_position(q - h * e))
                / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(J, J_fd, rtol=0, atol=2e-9)
        np.testing.assert_allclose(biped.swing_foot_velocity(q, dq), J @ dq, rtol=0, atol=1e-12)


def test_swing_foot_velocity_closed_form(biped):
    """Velocity of the CONVENTIONS.md swing foot along dq, by complex step."""
    h = 1e-30
    for q, dq in STATES:
        v_ref = conv_swing_foot(q + 1j * h * dq, biped.params).imag / h
        np.testing.assert_allclose(biped.swing_foot_velocity(q, dq), v_ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("which", ["biped", "other_biped"])
def test_com_position(which, request):
    model = request.getfixturevalue(which)
    p = model.params
    for q, _ in STATES:
        masses = conv_masses(q, p)
        total = sum(m for m, _ in masses)
        com_ref = sum(m * pos for m, pos in masses) / total
        np.testing.assert_allclose(model.com_position(q), com_ref, rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------ relabelling
def test_relabel_matrix(biped):
    R = biped.relabel_matrix
    np.testing.assert_array_equal(R, [[1, 1, 0], [0, -1, 0], [0, -1, 1]])
    np.testing.assert_array_equal(R @ R, np.eye(3))
    # A copy: mutating it does not change the model.
    R[0, 0] = 7.0
    assert biped.relabel_matrix[0, 0] == 1.0


def test_relabel_swaps_the_legs_geometrically(biped):
    """With q+ = R q-, the old swing foot becomes the origin: every point shifts by -p_swing(q-),
    and the new swing foot is the old stance foot."""
    R = biped.relabel_matrix
    for q, _ in STATES[:30]:
        shift = biped.swing_foot_position(q)
        qp = R @ q
        np.testing.assert_allclose(
            biped.hip_position(qp), biped.hip_position(q) - shift, atol=1e-12
        )
        np.testing.assert_allclose(
            biped.torso_position(qp), biped.torso_position(q) - shift, atol=1e-12
        )
        np.testing.assert_allclose(biped.swing_foot_position(qp), -shift, atol=1e-12)


# ----------------------------------------------------------------------------- parameters
def test_from_parameters(other_biped):
    given = BipedParameters(leg_mass=3, hip_mass=12, torso_mass=7, leg_length=0.8, torso_length=0.4)
    got = other_biped.params
    for field in (f.name for f in dataclasses.fields(BipedParameters)):
        assert getattr(got, field) == pytest.approx(getattr(given, field), rel=1e-14), field
    assert other_biped.total_mass == pytest.approx(2 * 3 + 12 + 7, rel=1e-14)
    assert got.total_mass == pytest.approx(25.0, rel=1e-14)
    for q, _ in STATES:
        np.testing.assert_allclose(
            other_biped.hip_position(q), [-0.8 * np.sin(q[0]), 0.8 * np.cos(q[0])], atol=1e-12
        )


def test_default_parameters_are_table_one(biped):
    p = biped.params
    assert (p.leg_mass, p.hip_mass, p.torso_mass) == (5.0, 15.0, 10.0)
    assert (p.leg_length, p.torso_length, p.gravity) == (1.0, 0.5, 9.81)
    assert biped.total_mass == pytest.approx(35.0, rel=1e-14)


def test_gravity_argument_scales_gravity_vector(biped):
    moon = ThreeLinkBiped(gravity=1.62)
    assert moon.params.gravity == 1.62
    for q, _ in STATES[:10]:
        np.testing.assert_allclose(
            moon.gravity_vector(q), biped.gravity_vector(q) * 1.62 / 9.81, rtol=1e-12, atol=1e-12
        )


# ------------------------------------------------------- generic layer: the double pendulum
DOUBLE_PENDULUM = (
    "cmeel.prefix/share/example-robot-data/robots/"
    "double_pendulum_description/urdf/double_pendulum_simple.urdf"
)


@pytest.fixture(scope="module")
def pendulum_urdf():
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (it is in the 'test' extra)")
    path = dist.locate_file(DOUBLE_PENDULUM)
    assert path.exists(), f"example-robot-data is installed but {path} is missing"
    return str(path)


def _floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def _pendulum_parameters(path: str) -> dict:
    """Masses, COM offsets, inertias and joint offsets read from the URDF with xml.etree."""
    root = ET.parse(path).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    assert joints["joint1"].get("type") == "revolute"
    assert joints["joint2"].get("type") == "revolute"
    assert joints["joint1"].find("parent").get("link") == "base_link"
    assert joints["joint1"].find("child").get("link") == "link1"
    assert joints["joint2"].find("parent").get("link") == "link1"
    assert joints["joint2"].find("child").get("link") == "link2"
    out = {}
    for name in ("joint1", "joint2"):
        j = joints[name]
        np.testing.assert_array_equal(_floats(j.find("axis").get("xyz")), [1, 0, 0])
        np.testing.assert_array_equal(_floats(j.find("origin").get("rpy")), [0, 0, 0])
        out[name] = _floats(j.find("origin").get("xyz"))
    for name in ("link1", "link2"):
        inertial = links[name].find("inertial")
        np.testing.assert_array_equal(_floats(inertial.find("origin").get("rpy")), [0, 0, 0])
        inertia = inertial.find("inertia")
        for off in ("ixy", "ixz", "iyz"):
            assert float(inertia.get(off)) == 0.0
        out[name] = {
            "mass": float(inertial.find("mass").get("value")),
            "com": _floats(inertial.find("origin").get("xyz")),
            "ixx": float(inertia.get("ixx")),  # about the COM, parallel to the joint axis x
        }
    return out


def _pendulum_closed_form(prm: dict, g: float):
    """Double pendulum about the x axis (motion in the y-z plane).

    Each offset is split into its part along the axis (irrelevant) and its (y, z) part in the
    plane. R_x(t) maps a planar offset (y, z) to (y c - z s, y s + z c). With the URDF's offsets
    along z only (checked): link 1 COM at distance a1, joint 2 at L1 along link 1, link 2 COM at
    a2 along link 2; the rotational inertias I_i about the COM and the axis x.
    """
    m1, m2 = prm["link1"]["mass"], prm["link2"]["mass"]
    c1, c2, d = prm["link1"]["com"], prm["link2"]["com"], prm["joint2"]
    for vec in (c1, c2, d):
        assert vec[1] == 0.0  # offsets in the plane lie along z
    a1, a2, L1 = c1[2], c2[2], d[2]
    I1, I2 = prm["link1"]["ixx"], prm["link2"]["ixx"]

    def mass_matrix(q):
        c2_ = np.cos(q[1])
        d22 = I2 + m2 * a2**2  # parallel-axis term m2 a2^2
        d12 = d22 + m2 * L1 * a2 * c2_
        d11 = I1 + m1 * a1**2 + I2 + m2 * (L1**2 + a2**2 + 2 * L1 * a2 * c2_)
        return np.array([[d11, d12], [d12, d22]])

    def gravity(q):
        # V = g (m1 a1 cos q1 + m2 (L1 cos q1 + a2 cos(q1 + q2))) + const
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        return np.array([-g * ((m1 * a1 + m2 * L1) * s1 + m2 * a2 * s12), -g * m2 * a2 * s12])

    return mass_matrix, gravity


def _pendulum_states(n=25):
    rng = np.random.default_rng(SEED + 2)
    return rng.uniform(-np.pi, np.pi, size=(n, 2))


def test_double_pendulum_pinocchio_matches_closed_form(pendulum_urdf):
    """The Pinocchio calls of the package's dynamics layer (crba, computeGeneralizedGravity,
    used by PlanarBiped.mass_matrix / gravity_vector) against the closed-form double pendulum,
    on a robot built by someone else."""
    prm = _pendulum_parameters(pendulum_urdf)
    model = pin.buildModelFromUrdf(pendulum_urdf)
    data = model.createData()
    assert model.nq == 2
    assert list(model.names)[1:] == ["joint1", "joint2"]
    np.testing.assert_array_equal(model.gravity.linear, [0.0, 0.0, -9.81])
    D_ref, G_ref = _pendulum_closed_form(prm, 9.81)
    for q in _pendulum_states():
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(M, D_ref(q), rtol=0, atol=1e-10)
        g = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(g, G_ref(q), rtol=0, atol=1e-10)
