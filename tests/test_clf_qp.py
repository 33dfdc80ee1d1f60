"""The CLF-QP: equal to feedback linearization when nothing binds, its constraints checked on
the returned torques with the robot's own dynamics (not the solver's word), its CLF against
finite differences of V along the flow, and solver failures as statuses."""

from __future__ import annotations

import numpy as np
import pytest

import biped_pin
from biped_pin import ClfQp, ClfQpSettings, FeedbackLinearization, WalkStatus, simulate

ROBOTS = {
    "three_link": (biped_pin.ThreeLinkBiped, biped_pin.default_gait),
    "rabbit": (biped_pin.rabbit, biped_pin.rabbit_gait),
}
SAME_TORQUE = 1e-6  # N m: the bound for "the same torques"
FORCE_TOL = 1e-6  # N: constraints on forces of hundreds of newtons, checked after the solve


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def setup(request):
    make_robot, make_gait = ROBOTS[request.param]
    biped, gait = make_robot(), make_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    return biped, gait, orbit


def _states(orbit):
    return [np.r_[orbit.q[k], orbit.dq[k]] for k in range(0, orbit.s.size, 10)]


def _reaction(biped, x, u):
    """[F_T, F_N] [N] under u, from the robot's stance dynamics (independent of the QP)."""
    n = biped.nq
    st = biped.stance_dynamics(x[:n], x[n:])
    ddq = np.linalg.solve(st.D, biped.input_matrix @ u - st.h)
    return st.grf_matrix @ ddq + st.grf_bias


def test_with_nothing_binding_it_is_feedback_linearization(setup):
    biped, gait, orbit = setup
    fl, qp = FeedbackLinearization(biped, gait), ClfQp(biped, gait)
    for x in _states(orbit):
        sol = qp.solve(x)
        assert not sol.failed and sol.slack <= 1e-9
        np.testing.assert_allclose(sol.u, fl.control(x).u, rtol=0, atol=SAME_TORQUE)


def test_off_the_orbit_too_on_the_three_link_biped():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    fl, qp = FeedbackLinearization(biped, gait), ClfQp(biped, gait)
    kick = np.r_[0.0, 0.02, -0.02, 0.1, -0.2, 0.2]  # rad, rad/s
    for x in _states(orbit):
        np.testing.assert_allclose(qp(x + kick), fl(x + kick), rtol=0, atol=SAME_TORQUE)


def test_the_same_walk(setup):
    biped, gait, orbit = setup
    x0 = np.r_[orbit.q[0], orbit.dq[0]]
    a = simulate(biped, FeedbackLinearization(biped, gait), x0, 3)
    b = simulate(biped, ClfQp(biped, gait), x0, 3)
    assert a.status == b.status == WalkStatus.COMPLETED
    np.testing.assert_allclose(
        [s.dtheta_minus for s in b.steps], [s.dtheta_minus for s in a.steps], rtol=0, atol=1e-8
    )
    np.testing.assert_allclose(b.steps[-1].x_plus, a.steps[-1].x_plus, rtol=0, atol=1e-8)


def test_the_clf_is_the_derivative_of_V_along_the_flow(setup):
    """V_dot from the QP's Lie derivatives against a central difference of V on the closed
    loop's own flow, and feedback linearization decreasing V at least at the rate c."""
    biped, gait, orbit = setup
    qp = ClfQp(biped, gait)
    fl = FeedbackLinearization(biped, gait)
    P = qp._P
    m = biped.nu

    def V(x):
        y, dy, _, _ = qp.outputs(x)
        eta = np.r_[y, dy]
        return float(eta @ P @ eta)

    kick = np.zeros(2 * biped.nq)
    kick[1 : 1 + m] = 0.03  # rad: away from the surface, so that V > 0
    dt = 1e-6  # s
    for x in _states(orbit)[1:-1]:
        xk = x + kick
        sol = qp.solve(xk)
        dx, _, _ = qp.closed_loop(xk)  # the flow under the QP's own torques
        fd = (V(xk + dt * dx) - V(xk - dt * dx)) / (2 * dt)
        assert abs(sol.V - V(xk)) <= 1e-12 * V(xk)
        assert sol.V_dot == pytest.approx(fd, rel=1e-5, abs=1e-8)
        assert sol.V_dot <= -qp.rate * sol.V + sol.slack + 1e-9 * (1 + sol.V)
        dx, _, _ = fl.closed_loop(xk)  # feedback linearization decreases V at least at rate c
        fd = (V(xk + dt * dx) - V(xk - dt * dx)) / (2 * dt)
        assert fd <= -qp.rate * sol.V * (1 - 1e-6)


def test_a_torque_limit_below_the_peak_holds_at_every_accepted_step():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    limit = 0.8 * orbit.peak_torque
    qp = ClfQp(biped, gait, ClfQpSettings(u_max=limit))
    x0 = np.r_[orbit.q[0], orbit.dq[0]]
    walk = simulate(biped, qp, x0, 3)
    mu = qp.settings.mu
    checked = 0
    for step in walk.steps:
        for x, u in zip(step.x, step.u, strict=True):
            assert np.abs(biped.motor_torques(u)).max() <= limit + 1e-9
            ft, fn = _reaction(biped, x, u)
            assert fn >= -FORCE_TOL and abs(ft) <= mu * fn + FORCE_TOL
            checked += 1
    assert checked > 100
    # The limit binds somewhere: the QP's torques differ from the unlimited law's there.
    assert any(step.saturated.any() for step in walk.steps)


def test_an_infeasible_qp_ends_the_walk_with_a_status():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    x0 = np.r_[orbit.q[0], orbit.dq[0]]
    weight = biped.total_mass * biped.gravity
    qp = ClfQp(biped, gait, ClfQpSettings(min_normal_force=10 * weight))  # cannot be met
    out = qp.control(x0)
    assert out.failed and "no solution" in out.message
    walk = simulate(biped, qp, x0, 2)
    assert walk.status == WalkStatus.CONTROLLER_FAILED
    assert "controller" in walk.message


@pytest.mark.parametrize(
    ("field", "value"),
    [("kp", 0.0), ("epsilon", -1.0), ("mu", -0.1), ("u_max", 0.0), ("slack_penalty", np.nan)],
)
def test_bad_settings_are_refused(field, value):
    with pytest.raises(biped_pin.ParameterError, match=field):
        ClfQpSettings(**{field: value})


def test_an_unknown_solver_is_refused():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    with pytest.raises(biped_pin.ParameterError, match="not installed"):
        ClfQp(biped, gait, ClfQpSettings(solver="no-such-solver"))


def test_the_compiled_backend_refuses_other_controllers():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    with pytest.raises(biped_pin.ParameterError, match="numba backend runs"):
        simulate(biped, ClfQp(biped, gait), np.r_[orbit.q[0], orbit.dq[0]], 1, backend="numba")
