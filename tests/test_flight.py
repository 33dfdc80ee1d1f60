"""The flight phase (robot/flight.py) against physics that does not come from it.

Free flight: the centre of mass falls on a parabola and the angular momentum about it stays
constant, whatever the motors do. The CasADi planar tree (another formulation of the same
dynamics) gives the same acceleration and touchdown. Touchdown with the first foot at rest is
the stance impact map. Lift-off: where the pinned foot's ground force reaches zero, the pinned
and the free accelerations agree, and the free foot rises exactly when the force would have
gone on pulling.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import biped_pin
from biped_pin.exceptions import ModelError, StateError
from biped_pin.robot import flight
from biped_pin.robot.planar_tree import planar_tree
from biped_pin.robot.symbolic import SymbolicTree

ROBOTS = ("three_link", "rabbit", "rabbit_motors")  # the last with its rotors' inertia
TIGHT = 1e-12  # the integrator's rtol and atol
PARABOLA_TOL = 1e-9  # [m] the COM's distance from its ballistic parabola
MOMENTUM_TOL = 1e-9  # angular momentum drift relative to its scale
CROSS_TOL = 1e-10  # Pinocchio against the CasADi tree, relative to the terms' scale
SAME_TOL = 1e-12  # touchdown from rest against impact_map
LIFTOFF_TOL = 1e-9  # pinned against free acceleration at lift-off [rad/s^2, m/s^2]
FLIGHT_TIME = 0.3  # [s]
TORQUE = 3.0  # [N m] amplitude of the motors' sinusoids in flight
FOOT = 2  # the extended coordinates start with the foot's x and z


def _robot(name):
    if name == "rabbit_motors":
        return biped_pin.shipped_robot("rabbit", motors=True)
    return biped_pin.shipped_robot(name)


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return _robot(request.param)


def _flight_state(robot, seed):
    """A flight state away from the ground with nonzero velocities everywhere."""
    rng = np.random.default_rng(seed)
    q = robot.standing_configuration(0.2) + rng.uniform(-0.2, 0.2, robot.nq)
    dq = rng.uniform(-1.0, 1.0, robot.nq)
    qe = np.concatenate([[0.1, 0.4], q])
    dqe = np.concatenate([[0.8, 1.5], dq])
    return qe, dqe


def _torques(robot, seed):
    """u(t): a sinusoid of its own frequency and phase on every input [N m]."""
    rng = np.random.default_rng(seed)
    omega = rng.uniform(5.0, 20.0, robot.nu)  # [rad/s]
    phase = rng.uniform(0.0, 2 * np.pi, robot.nu)
    return lambda t: TORQUE * np.sin(omega * t + phase)


# ------------------------------------------------------------------ independent physics
def _tree_momentum(tree, qe, dqe, rotors=0):
    """Angular momentum about the COM (world y) and COM of the planar tree's bodies: point
    masses at ``sum_b Rot(theta_b) com[k, b]`` from the foot, spinning at ``A dq``. The last
    ``rotors`` bodies are the motors' reflected inertia (massless, turning with their joint's
    relative angle, not a world pitch): kinetic energy but not part of the links' momentum."""
    A = np.asarray(tree.angle_matrix)
    theta = A @ qe[FOOT:] + np.asarray(tree.angle_offset)
    omega = A @ dqe[FOOT:]
    c, s = np.cos(theta), np.sin(theta)
    pos, vel = [], []
    for k in range(len(tree.mass)):
        V = tree.com[k]
        rx, rz = c * V[:, 0] + s * V[:, 1], -s * V[:, 0] + c * V[:, 1]
        pos.append(qe[:FOOT] + np.array([rx.sum(), rz.sum()]))
        # d Rot(theta) v / d theta = (rz, -rx): a quarter turn of the rotated vector
        vel.append(dqe[:FOOT] + np.array([(rz * omega).sum(), (-rx * omega).sum()]))
    m = np.asarray(tree.mass)
    pos, vel = np.array(pos), np.array(vel)
    com = m @ pos / m.sum()
    r = pos - com
    links = len(tree.inertia) - rotors
    spin = np.asarray(tree.inertia)[:links] @ omega[:links]
    L = m @ (r[:, 1] * vel[:, 0] - r[:, 0] * vel[:, 1]) + spin
    return float(L), com, m @ vel / m.sum()


def test_state_maps_feet_and_com_are_the_stance_models_moved(robot):
    """The foot sits at p moving with dp; the swing foot and the COM are the stance model's
    plus p (and dp); the inverse map gives the extended state back."""
    qe, dqe = _flight_state(robot, 1)
    q, dq = qe[FOOT:], dqe[FOOT:]
    feet = flight.foot_points(robot, qe, dqe)
    np.testing.assert_allclose(feet.stance_position, qe[:FOOT], atol=1e-14)
    np.testing.assert_allclose(feet.stance_velocity, dqe[:FOOT], atol=1e-14)
    np.testing.assert_allclose(
        feet.swing_position, qe[:FOOT] + robot.swing_foot_position(q), atol=1e-14
    )
    np.testing.assert_allclose(
        feet.swing_velocity, dqe[:FOOT] + robot.swing_foot_velocity(q, dq), atol=1e-13
    )
    com = flight.com_state(robot, qe, dqe)
    np.testing.assert_allclose(com.position, qe[:FOOT] + robot.com_position(q), atol=1e-14)
    h = 1e-6  # central difference of the COM along dq: O(h^2) error
    rate = (robot.com_position(q + h * dq) - robot.com_position(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(com.velocity, dqe[:FOOT] + rate, atol=1e-8)
    rotors = len(robot.motors or ())
    L, c_tree, v_tree = _tree_momentum(planar_tree(robot), qe, dqe, rotors)
    np.testing.assert_allclose(com.position, c_tree, atol=1e-12)
    np.testing.assert_allclose(com.velocity, v_tree, atol=1e-12)
    assert flight.angular_momentum(robot, qe, dqe) == pytest.approx(L, abs=1e-11)
    qe_back, dqe_back = flight.extended_state(robot, *flight.flight_state(robot, qe, dqe))
    wrapped = np.angle(np.exp(1j * (qe_back - qe)))  # continuous joints come back in (-pi, pi]
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-13)
    np.testing.assert_allclose(dqe_back, dqe, atol=1e-13)


@pytest.mark.parametrize("name", ROBOTS)
def test_free_flight_com_parabola_and_constant_angular_momentum(name):
    """The rotors' reflected inertia (Pinocchio's armature, on the joints only) leaves the
    pitch's row of the mass matrix alone: the momentum stays constant with motors too."""
    robot = _robot(name)
    qe0, dqe0 = _flight_state(robot, 2)
    u = _torques(robot, 3)
    n = FOOT + robot.nq

    def rhs(t, x):
        return np.concatenate([x[n:], flight.flight_acceleration(robot, x[:n], x[n:], u(t))])

    times = np.linspace(0.0, FLIGHT_TIME, 31)
    sol = solve_ivp(
        rhs,
        (0.0, FLIGHT_TIME),
        np.concatenate([qe0, dqe0]),
        "DOP853",
        times,
        rtol=TIGHT,
        atol=TIGHT,
    )
    assert sol.success, sol.message
    start = flight.com_state(robot, qe0, dqe0)
    L0 = flight.angular_momentum(robot, qe0, dqe0)
    scale = max(1.0, abs(L0))
    gz = np.array([0.0, robot.gravity])
    parabola_error, momentum_drift, motion = 0.0, 0.0, 0.0
    for t, x in zip(sol.t, sol.y.T, strict=True):
        c = flight.com_state(robot, x[:n], x[n:])
        ballistic = start.position + start.velocity * t - gz * t**2 / 2
        parabola_error = max(parabola_error, float(np.abs(c.position - ballistic).max()))
        momentum_drift = max(momentum_drift, abs(flight.angular_momentum(robot, x[:n], x[n:]) - L0))
        motion = max(motion, float(np.abs(x[FOOT:n] - qe0[FOOT:]).max()))
    print(
        f"{name}: COM parabola error {parabola_error:.2e} m, angular momentum drift "
        f"{momentum_drift / scale:.2e} (L0 = {L0:.4g} kg m^2/s)"
    )
    assert motion > 0.05  # the joints did move: the torques are not idle
    assert parabola_error <= PARABOLA_TOL
    assert momentum_drift <= MOMENTUM_TOL * scale


# ------------------------------------------------------------------ the CasADi tree
def _symbolic(robot):
    tree = SymbolicTree(planar_tree(robot))
    n = robot.nq
    q, dq, u = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("u", robot.nu)
    dqe = ca.SX.sym("dqe", n + FOOT)
    acc = ca.Function("acc", [q, dq, u], [tree.flight_acceleration(q, dq, u)])
    imp = tree.impact_from(q, dqe)
    impact = ca.Function("imp", [q, dqe], [imp.dq_plus, imp.impulse, imp.swing_foot_velocity])
    return acc, impact


def _close(ours, theirs, tol):
    theirs = np.asarray(theirs, dtype=float).ravel()
    scale = max(1.0, float(np.abs(theirs).max()))
    error = float(np.abs(np.asarray(ours, dtype=float).ravel() - theirs).max())
    assert error <= tol * scale, (error, scale)
    return error / scale


def test_flight_acceleration_and_touchdown_are_the_symbolic_trees(robot):
    acc, impact = _symbolic(robot)
    rng = np.random.default_rng(4)
    worst = [0.0, 0.0]
    for _ in range(5):
        q = robot.standing_configuration(0.2) + rng.uniform(-0.4, 0.4, robot.nq)
        qe = np.concatenate([rng.uniform(-1.0, 1.0, FOOT), q])
        dqe = rng.uniform(-2.0, 2.0, FOOT + robot.nq)
        u = rng.uniform(-20.0, 20.0, robot.nu)
        ours = flight.flight_acceleration(robot, qe, dqe, u)
        worst[0] = max(worst[0], _close(ours, acc(q, dqe[FOOT:], u), CROSS_TOL))
        # The affine form a controller uses, against the same tree: a0 + A u for this u, and
        # A's columns as the tree's response to each unit input.
        a0, A = flight.flight_acceleration_map(robot, qe, dqe)
        _close(a0 + A @ u, acc(q, dqe[FOOT:], u), CROSS_TOL)
        free = np.asarray(acc(q, dqe[FOOT:], np.zeros(robot.nu)), dtype=float).ravel()
        for i, e in enumerate(np.eye(robot.nu)):
            unit = np.asarray(acc(q, dqe[FOOT:], e), dtype=float).ravel() - free
            _close(A[:, i], unit, CROSS_TOL)
        result = flight.flight_impact(robot, qe, dqe)
        dq_plus, impulse, foot_velocity = impact(q, dqe)
        for a, b in (
            (result.x_plus[robot.nq :], dq_plus),
            (result.impulse, impulse),
            (result.swing_foot_velocity, foot_velocity),
        ):
            worst[1] = max(worst[1], _close(a, b, CROSS_TOL))
        np.testing.assert_allclose(
            result.x_plus[: robot.nq], robot.relabel(np.r_[q, q])[: robot.nq]
        )
    print(f"Pinocchio vs CasADi: acceleration {worst[0]:.2e}, impact {worst[1]:.2e} (relative)")


def test_touchdown_from_rest_is_the_impact_map(robot):
    rng = np.random.default_rng(5)
    fields = ("x_minus", "x_plus", "impulse", "swing_foot_velocity", "dqe_plus")
    for _ in range(3):
        q = robot.standing_configuration(0.3) + rng.uniform(-0.2, 0.2, robot.nq)
        dq = rng.uniform(-2.0, 2.0, robot.nq)
        ref = robot.impact_map(np.concatenate([q, dq]))
        for p in ((0.0, 0.0), (1.7, -0.3)):  # the foot's place does not matter (translation)
            ours = flight.flight_impact(robot, np.r_[p, q], np.r_[0.0, 0.0, dq])
            for field in fields:
                a, b = getattr(ours, field), getattr(ref, field)
                np.testing.assert_allclose(a, b, rtol=0, atol=SAME_TOL * max(1.0, np.abs(b).max()))
        # A moving foot changes the impact: the flight touchdown is not the stance one.
        moving = flight.flight_impact(robot, np.r_[0.0, 0.0, q], np.r_[0.5, -1.0, dq])
        assert np.abs(moving.impulse - ref.impulse).max() > 1e-3


# ------------------------------------------------------------------ lift-off
def _force_law(robot, x0, sign, crossing):
    """u(t, q, dq) that makes the pinned foot's ground force ``F(t) = s(t) F(x0, 0)`` exactly,
    with ``s(t) = sign (1 - t / crossing)``, by the force's linearity in u: the whole force
    (both components) crosses zero at ``t = crossing``."""
    n = robot.nq
    F0 = robot.ground_reaction(x0[:n], x0[n:], np.zeros(robot.nu))

    def law(t, q, dq):
        b = robot.ground_reaction(q, dq, np.zeros(robot.nu))
        A = np.column_stack([robot.ground_reaction(q, dq, e) - b for e in np.eye(robot.nu)])
        target = sign * (1.0 - t / crossing) * F0
        return np.linalg.lstsq(A, target - b, rcond=None)[0]

    return law


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["pushing-then-pulling", "pulling-then-pushing"])
def test_lift_off_where_the_normal_force_crosses_zero(robot, sign):
    n = robot.nq
    rng = np.random.default_rng(6)
    x0 = np.concatenate([robot.standing_configuration(0.2), rng.uniform(-0.3, 0.3, n)])
    crossing = 0.05  # [s]
    law = _force_law(robot, x0, sign, crossing)

    def stance(t, x):
        return np.concatenate([x[n:], robot.forward_dynamics(x[:n], x[n:], law(t, x[:n], x[n:]))])

    def normal_force(t, x):
        return flight.stance_liftoff_force(robot, x[:n], x[n:], law(t, x[:n], x[n:]))

    normal_force.terminal = True
    window = 2 * crossing
    sol = solve_ivp(
        stance, (0.0, window), x0, "DOP853", rtol=TIGHT, atol=TIGHT, events=normal_force
    )
    assert sol.status == 1 and len(sol.t_events[0]) == 1, sol.message
    t_off, x_off = float(sol.t_events[0][0]), sol.y_events[0][0]
    assert t_off == pytest.approx(crossing, abs=1e-6)
    q, dq = x_off[:n], x_off[n:]
    u = law(t_off, q, dq)
    force = robot.ground_reaction(q, dq, u)
    assert np.abs(force).max() <= 1e-9 * robot.total_mass * robot.gravity
    ddqe = flight.flight_acceleration(robot, np.r_[0.0, 0.0, q], np.r_[0.0, 0.0, dq], u)
    ddq = robot.forward_dynamics(q, dq, u)
    np.testing.assert_allclose(ddqe[FOOT:], ddq, rtol=0, atol=LIFTOFF_TOL)
    np.testing.assert_allclose(ddqe[:FOOT], 0.0, rtol=0, atol=LIFTOFF_TOL)
    gap, foot = np.abs(ddqe[FOOT:] - ddq).max(), np.abs(ddqe[:FOOT]).max()
    print(f"lift-off at {t_off:.6f} s: |ddq_stance - ddq_flight| {gap:.2e}, foot {foot:.2e}")

    # Just after: the pinned force's sign, and the free foot's height.
    after = 0.01  # [s]
    later = solve_ivp(stance, (t_off, t_off + after), x_off, "DOP853", rtol=TIGHT, atol=TIGHT)
    x_later = later.y[:, -1]
    fn_after = normal_force(t_off + after, x_later)
    m = FOOT + n

    def free(t, x):
        u_t = law(t, x[FOOT:m], x[m + FOOT :])
        return np.concatenate([x[m:], flight.flight_acceleration(robot, x[:m], x[m:], u_t)])

    start = np.concatenate([[0.0, 0.0], q, [0.0, 0.0], dq])
    up = solve_ivp(free, (t_off, t_off + after), start, "DOP853", rtol=TIGHT, atol=TIGHT)
    height = flight.foot_points(robot, up.y[:m, -1], up.y[m:, -1]).stance_position[1]
    print(f"F_N after {after} s: {fn_after:.4g} N; free foot height {height:.3g} m")
    assert abs(height) > 1e-7  # well above the integration error
    assert (height > 0) == (fn_after < 0)


# ------------------------------------------------------------------ bad input
def test_bad_input_is_the_packages_error(robot):
    qe, dqe = _flight_state(robot, 7)
    u = np.zeros(robot.nu)
    with pytest.raises(StateError, match="qe"):
        flight.flight_acceleration(robot, qe[1:], dqe, u)
    with pytest.raises(StateError, match="dqe"):
        flight.flight_acceleration(robot, qe, np.r_[dqe, 0.0], u)
    with pytest.raises(StateError, match="u"):
        flight.flight_acceleration(robot, qe, dqe, np.zeros(robot.nu + 1))
    bad = qe.copy()
    bad[3] = np.nan
    for function in (
        flight.flight_state,
        flight.com_state,
        flight.angular_momentum,
        flight.foot_points,
        flight.flight_impact,
        flight.flight_acceleration_map,
    ):
        with pytest.raises(StateError, match="non-finite"):
            function(robot, bad, dqe)
        with pytest.raises(StateError):
            function(robot, qe, dqe[:-1])
    with pytest.raises(StateError, match="non-finite"):
        flight.flight_acceleration(robot, qe, dqe, np.full(robot.nu, np.inf))
    with pytest.raises(StateError):
        flight.stance_liftoff_force(robot, qe[FOOT:], dqe, u)
    with pytest.raises(StateError):
        flight.extended_state(robot, np.zeros(robot.model.nq + 1), np.zeros(robot.model.nv))
    with pytest.raises(ModelError):
        flight.flight_acceleration("rabbit", qe, dqe, u)
