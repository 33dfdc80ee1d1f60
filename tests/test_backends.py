"""Every registered backend against the reference (Pinocchio + SciPy's DOP853), walk for walk.

The ``"scipy"`` backend shares the reference's integrator and events and takes the compiled
planar tree's right-hand side where the fast path applies: it agrees far tighter than the
bounds below (see test_backend_registry.py for its own bounds).

Both backends run the same algorithm; they differ in how the dynamics are computed (Pinocchio's
algorithms against the planar tree) and so in round-off, which the integrator's error estimate
amplifies into sample times that differ at about 1e-7 s. Touchdowns are located to 1e-12 s, so
the states at every touchdown must agree to 1e-9 and the statuses and messages exactly.
A saturated torque is the exception: its kink lets round-off flip a step's acceptance, and the
walks then differ by up to the integration error (bounded by that, measured, below).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import biped_pin
from biped_pin import BipedParameters, FeedbackLinearization, simulate
from biped_pin.exceptions import ParameterError
from biped_pin.hzd.gait import default_scuff_band
from biped_pin.walking.backends import backend_names
from biped_pin.walking.batch import simulate_batch

pytestmark = [pytest.mark.compiled, pytest.mark.slow]  # the kernels: minutes to compile cold

DATA = Path(__file__).parent / "data"
STATE_TOL = 1e-9  # touchdown states [rad, rad/s]
TIME_TOL = 1e-9  # step periods [s]
# Work, peak torque and cost of transport are sums and maxima over the integrator's samples
# (trapezoid rule): a step-size decision near err = 1 that round-off flips moves the samples,
# and these figures by the order of the quadrature's own error (~1e-5 relative here).
REGRID_TOL = 1e-4
SATURATION = 30.0  # a motor torque bound the walks reach [N m]
TIGHT = {"rtol": 1e-11, "atol": 1e-12}  # integrator tolerances [-, rad and rad/s]


def _start(biped, gait):
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    return gait.state(gait.theta_plus, orbit.dtheta_plus)


def _words(message: str) -> str:
    """A message with its figures blanked (they are read at a sample)."""
    return re.sub(r"[-+]?\d+(\.\d+)?", "#", message)


def assert_same_walk(ref, ours):
    assert ours.status is ref.status
    assert ours.failed_step == ref.failed_step
    assert len(ours.steps) == len(ref.steps)
    last = ref.steps[-1] if ref.steps else None
    located = ref.failed_time is None or ref.status.value in ("time limit", "stalled")
    if located or last is None or len(last.t) < 2:
        # Endings at a located touchdown or at a time limit: the same to the last digit.
        assert ours.message == ref.message
        if ref.failed_time is not None:
            assert ours.failed_time == pytest.approx(ref.failed_time, abs=1e-9)
    else:
        # A fall or a contact failure is seen at the first integrator sample that shows it:
        # its time is defined to the sample spacing (the same failure, the same step).
        spacing = float(np.max(np.diff(last.t)))
        assert abs(ours.failed_time - ref.failed_time) < spacing
        assert _words(ours.message) == _words(ref.message)
    for a, b in zip(ref.steps, ours.steps, strict=True):
        assert (a.x_plus is None) == (b.x_plus is None)
        np.testing.assert_allclose(b.x[0], a.x[0], rtol=0, atol=STATE_TOL)
        assert b.stance_foot_x == pytest.approx(a.stance_foot_x, abs=STATE_TOL)
        if a.x_minus is not None:
            np.testing.assert_allclose(b.x_minus, a.x_minus, rtol=0, atol=STATE_TOL)
            assert b.period == pytest.approx(a.period, abs=TIME_TOL)
            np.testing.assert_allclose(b.impulse, a.impulse, rtol=0, atol=1e-7)
        if a.x_plus is not None:
            np.testing.assert_allclose(b.x_plus, a.x_plus, rtol=0, atol=STATE_TOL)
        assert b.work == pytest.approx(a.work, rel=REGRID_TOL, abs=1e-9)
        assert b.peak_torque == pytest.approx(a.peak_torque, rel=REGRID_TOL)
        assert b.x.shape[1] == a.x.shape[1]
    assert ours.cost_of_transport == pytest.approx(
        ref.cost_of_transport, rel=REGRID_TOL, nan_ok=True
    )


#: Every registered backend but the reference, each compared with it walk for walk.
OTHERS = tuple(name for name in backend_names() if name != "pinocchio")


def both(biped, controller, x0, steps=10, **kw):
    """The reference's walk and the compiled backend's, after every other registered backend
    was checked against the reference too (returns the reference's and numba's)."""
    ref = simulate(biped, controller, x0, steps, backend="pinocchio", **kw)
    walks = {}
    for name in OTHERS:
        walks[name] = simulate(biped, controller, x0, steps, backend=name, **kw)
        try:
            assert_same_walk(ref, walks[name])
        except AssertionError as exc:
            raise AssertionError(f"backend {name!r}: {exc}") from exc
    return ref, walks["numba"]


@pytest.fixture(scope="module")
def robots(biped, gait, rabbit):
    _, toml = biped_pin.shipped_robot_files("rabbit")
    frost = biped_pin.load_robot(DATA / "five_link_walker_frost_style.urdf", toml)
    rgait = biped_pin.rabbit_gait()
    return {
        "three_link": (biped, gait),
        "rabbit": (rabbit, rgait),
        "frost_style": (frost, rgait),
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", ["three_link", "rabbit", "frost_style"])
def test_the_backends_walk_the_same_orbit(robots, name):
    biped, gait = robots[name]
    ref, ours = both(biped, FeedbackLinearization(biped, gait), _start(biped, gait))
    assert ref.completed
    # Every sample of the compiled walk is a state of the same trajectory: its first sample
    # and its located touchdowns agree; the sample counts agree too (same step control).
    assert [len(s.t) for s in ours.steps] == [len(s.t) for s in ref.steps]


def test_the_compiled_touchdown_locator_is_the_reference_one(biped, controller, gait, monkeypatch):
    """Both locators from the same brackets: the same touchdown time to 1e-14 s and the same
    state to 1e-12 (the reference one after at most three re-integrations; the compiled one's
    count is not observable from here, its result is)."""
    from biped_pin.walking.backends import compiled
    from biped_pin.walking.backends import reference as sim

    ref = simulate(biped, controller, _start(biped, gait), 3)
    runner = sim._StepRunner(biped, controller, ref.options)
    P = compiled.walk_kernel_inputs(biped, controller, ref.options)
    Z = compiled._make_workspace(P)
    calls = []
    integrate = sim._StepRunner.integrate_to
    monkeypatch.setattr(
        sim._StepRunner, "integrate_to", lambda self, *a: calls.append(1) or integrate(self, *a)
    )
    for step in ref.steps:
        ta, xa, t_event = step.t[-2], step.x[-2], step.t[-1]
        for stretch in (1.01, 1.5, 4.0):  # brackets of different widths around the touchdown
            tb = ta + stretch * (t_event - ta)
            xb = integrate(runner, ta, xa, tb)
            calls.clear()
            t_py, x_py = runner.locate(ta, xa, tb, xb)
            assert len(calls) <= 3
            ok, t_nb, x_nb = compiled._locate(P, Z, ta, xa, tb, xb)
            assert ok
            assert abs(t_nb - t_py) <= 1e-14 and abs(t_py - t_event) <= 1e-12
            np.testing.assert_allclose(x_nb, x_py, rtol=0, atol=1e-12)


def _general(P):
    """The kernels' inputs P with the fast path off (the general closed loop everywhere)."""
    return (*P[:8], False, *P[9:])


def _fast_and_general(P, Z, x):
    """At x: dx/dt from the general compiled closed loop and from the fast path's stage
    function; a sample's row and dx/dt from the general sample and the fast path's."""
    from biped_pin.walking.backends import compiled, fast_path

    general_P = _general(P)
    general = np.empty_like(x)
    compiled._rhs(general_P, x, general, Z[0], Z[1], Z[2], Z[7])
    fast = np.full_like(x, np.nan)
    Z[7][:] = np.nan  # the fast path must not read scratch it did not write
    fast_path._fast_closed_loop(P[11], P[9], P[10], x, fast, Z[7])
    width = 1 + x.size + 8 + 3 * P[0][7].shape[1]
    rows = np.full((2, width), np.nan)
    dxs = np.full((2, x.size), np.nan)
    compiled._sample(general_P, x, rows[0], dxs[0], Z[2], Z[0], Z[1], Z[3], Z[7])
    Z[7][:] = np.nan
    fast_path._fast_sample(P[12], P[9], P[10], x, rows[1], dxs[1], Z[7])
    return (general, rows[0, 1:], dxs[0]), (fast, rows[1, 1:], dxs[1])


def _identity_coordinates(P):
    """P with the gait's coordinates replaced by (theta = q[0], outputs = q[1:]): a synthetic
    gait on which the fast path applies, for robots whose shipped gait's coordinates differ."""
    from biped_pin.walking.backends import compiled, fast_path

    G = list(P[3])
    n = G[4].size
    G[4] = np.eye(n)[0].copy()  # c
    G[6] = np.ascontiguousarray(np.eye(n)[1:])  # H0
    G[7] = np.eye(n)  # Hinv
    G[8] = True
    G = tuple(G)
    plain, par, layout = fast_path.plain_inputs(P[1], G, P[4], P[2])
    assert plain
    stage, sample = fast_path.fast_path_addresses(par, layout)
    P = (*P[:3], G, *P[4:8], plain, par, layout, stage, sample)
    return P, compiled._make_workspace(P)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["three_link", "heavy_legs", "rabbit_shape"])
def test_the_closed_loops_fast_path_is_the_general_loop_bit_for_bit(robots, case):
    """The integrator's stages and samples take the fast path (compiled per robot shape) when
    it applies: it must give the general loop's dx/dt and sample rows (x, foot and hip
    positions, ground reaction, torques, outputs) to the last bit (the same arithmetic in the
    same order), at states around the orbit and far from it: on the shipped robot, on one with other
    masses (same shape, other parameters) and on RABBIT's shape (5 joints, 4 outputs) with
    synthetic (theta, outputs) coordinates."""
    from biped_pin.walking.backends import compiled

    biped, gait = robots["rabbit" if case == "rabbit_shape" else "three_link"]
    if case == "heavy_legs":
        biped = biped_pin.ThreeLinkBiped.from_parameters(BipedParameters(leg_mass=6.0))
    controller = FeedbackLinearization(biped, gait)
    x0 = _start(biped, gait)
    opts = biped_pin.SimulationOptions(scuff_band=default_scuff_band(biped))
    P = compiled.walk_kernel_inputs(biped, controller, opts)
    if case == "rabbit_shape":
        P, Z = _identity_coordinates(P)
    else:
        Z = compiled._make_workspace(P)
    assert P[8]
    rng = np.random.default_rng(7)
    for scale in (0.05, 0.5, 2.0):
        for x in [x0] + [x0 + scale * rng.standard_normal(x0.shape) for _ in range(25)]:
            general, fast = _fast_and_general(P, Z, x)
            for ours, theirs in zip(fast, general, strict=True):
                assert np.all(np.isfinite(theirs))
                assert np.array_equal(ours, theirs), (x, ours - theirs)


def test_the_fast_path_is_taken_only_where_it_applies(biped, gait, robots):
    """Model mismatch, a torque limit or coordinates other than (theta, outputs) need the
    general loop: the fast path is off for them (their walks agree with the reference path in
    the tests above)."""
    from biped_pin.walking.backends import compiled

    def plain(robot, controller):
        opts = biped_pin.SimulationOptions(scuff_band=default_scuff_band(robot))
        P = compiled.walk_kernel_inputs(robot, controller, opts)
        assert (P[11] != 0 and P[12] != 0) == P[8]  # the fast path's functions exactly when on
        return P[8]

    heavy = biped_pin.ThreeLinkBiped.from_parameters(BipedParameters(leg_mass=6.0))
    assert plain(biped, FeedbackLinearization(biped, gait))
    assert not plain(heavy, FeedbackLinearization(biped, gait))
    assert not plain(biped, FeedbackLinearization(biped, gait, u_max=30.0))
    rabbit, rgait = robots["rabbit"]
    assert not plain(rabbit, FeedbackLinearization(rabbit, rgait))


def test_walks_on_the_fast_path_are_the_general_kernels_walks_bit_for_bit(biped, gait):
    """Whole walks (kicked starts, falls among them) with the fast path on and forced off:
    every step figure, touchdown state and sample the same to the last bit."""
    from biped_pin.walking.backends import compiled

    controller = FeedbackLinearization(biped, gait)
    opts = biped_pin.SimulationOptions(scuff_band=default_scuff_band(biped), record="full")
    P = compiled.walk_kernel_inputs(biped, controller, opts)
    assert P[8]
    x0 = _start(biped, gait)
    rng = np.random.default_rng(3)
    statuses = set()
    width = 1 + x0.size + 8 + 3 * biped.nu
    for kick in [np.zeros(3)] + [rng.normal(0.0, 0.15, 3) for _ in range(11)]:
        x = x0 + np.r_[np.zeros(3), kick]
        walks = [
            compiled.walk_kernel(inputs, x, 0.0, 0.0, 0, 6, np.empty((2, width)), 0)
            for inputs in (P, _general(P))
        ]
        fast, general = walks
        assert fast[:2] == general[:2] and fast[3] == general[3] and fast[6] == general[6]
        assert fast[4] == general[4] and (fast[2] == general[2] or np.isnan(fast[2]))
        np.testing.assert_array_equal(fast[5], general[5])  # the step table
        assert fast[8] == general[8]
        np.testing.assert_array_equal(fast[7][: fast[8]], general[7][: general[8]])  # samples
        statuses.add(int(fast[0]))
    assert 0 in statuses and len(statuses) > 1  # walks that completed and walks that failed


@pytest.mark.slow
@pytest.mark.parametrize("name", ["three_link", "rabbit"])
def test_perturbed_starts_agree(robots, name):
    biped, gait = robots[name]
    x0 = _start(biped, gait)
    rng = np.random.default_rng(7)
    for _ in range(3):
        kick = np.r_[np.zeros(biped.nq), rng.normal(0.0, 0.15, biped.nq)]
        both(biped, FeedbackLinearization(biped, gait), x0 + kick, steps=6)


def _cases(biped, gait):
    x0 = _start(biped, gait)
    fl = FeedbackLinearization(biped, gait)
    n = biped.nq
    fall = x0 + np.r_[np.zeros(n), -0.8 * x0[n:]]
    return {
        "fell": (fl, fall, {}),
        "slipped": (fl, x0, {"mu": 0.05}),
        "lifted": (fl, x0, {"min_normal_force": 1e4}),
        "stalled": (fl, x0, {"max_step_duration": 0.2}),
        "time limit": (fl, x0, {"max_walk_duration": 2.0}),
        "phase guard": (fl, x0, {"guard": "phase"}),
        "no contact checks": (fl, x0, {"contact_checks": False, "mu": 0.05}),
        "touchdowns only": (fl, x0, {"record": "touchdowns"}),
        # The clipped torque's kink makes the error estimate's accept/reject decisions there
        # flip on round-off, so at the default tolerances the backends agree only to the
        # integration error itself (test_saturated_walks_agree_to_the_integration_error); at
        # these tolerances that error is far below STATE_TOL and the 1e-9 bounds apply.
        "saturated": (FeedbackLinearization(biped, gait, u_max=SATURATION), x0, TIGHT),
        "integration failed": (fl, x0, {"rtol": 1e-14, "atol": 1e-16}),
    }


@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    [
        "fell",
        "slipped",
        "lifted",
        "stalled",
        "time limit",
        "phase guard",
        "no contact checks",
        "touchdowns only",
        "saturated",
    ],
)
def test_every_ending_agrees_on_the_three_link_robot(biped, gait, case):
    controller, x0, options = _cases(biped, gait)[case]
    ref, _ = both(biped, controller, x0, steps=4, **options)
    expected = {
        "fell": "fell",
        "slipped": "stance foot slipped",
        "lifted": "stance foot lifted",
        "stalled": "stalled",
        "time limit": "time limit",
    }
    if case in expected:  # the case really exercises that ending
        assert ref.status.value == expected[case]


@pytest.mark.slow
def test_rabbit_endings_agree(robots):
    biped, gait = robots["rabbit"]
    for case in ("fell", "slipped", "stalled", "saturated"):
        controller, x0, options = _cases(biped, gait)[case]
        both(biped, controller, x0, steps=3, **options)


def _touchdown_gap(a, b) -> float:
    """The largest difference between two walks' pre-impact states [rad, rad/s]."""
    pairs = zip(a.steps, b.steps, strict=True)
    return max(float(np.max(np.abs(s.x_minus - r.x_minus))) for s, r in pairs)


@pytest.mark.slow
def test_saturated_walks_agree_to_the_integration_error(robots):
    """At the default tolerances a saturated walk is only as exact as its integration: each
    backend's walk is within its integration error of the exact one, so two of them are within
    twice the reference's own error, measured against a walk at tolerances 1000 times tighter
    (about 1.7e-8 for RABBIT; the backends differ by ~1e-9)."""
    biped, gait = robots["rabbit"]
    controller = FeedbackLinearization(biped, gait, u_max=SATURATION)
    x0 = _start(biped, gait)
    ref = simulate(biped, controller, x0, 3, backend="pinocchio")
    assert ref.completed
    torques = np.concatenate([np.abs(s.u).ravel() for s in ref.steps])
    assert torques.max() == pytest.approx(SATURATION)  # the bound is really reached
    exact = simulate(biped, controller, x0, 3, backend="pinocchio", rtol=1e-12, atol=1e-13)
    error = _touchdown_gap(ref, exact)
    assert 0.0 < error < 1e-6
    for name in OTHERS:
        ours = simulate(biped, controller, x0, 3, backend=name)
        assert ours.status is ref.status
        assert _touchdown_gap(ours, ref) <= 2 * error, name


def test_the_reports_gait_fails_the_same_way(biped):
    gait = biped_pin.BezierGait.from_seed_vector()
    controller = FeedbackLinearization(biped, gait, *biped_pin.REPORT_GAINS)
    x0 = gait.state(gait.theta_plus, -1.0)
    ref, _ = both(biped, controller, x0, steps=10)
    assert not ref.completed


def test_model_mismatch_and_perturbations_agree(biped, gait):
    heavy = biped_pin.ThreeLinkBiped.from_parameters(BipedParameters(leg_mass=6.0))
    controller = FeedbackLinearization(biped, gait)
    x0 = _start(biped, gait)
    ref, _ = both(heavy, controller, x0, steps=6)
    assert ref.completed

    def kick(k, x):
        x[biped.nq] += 0.05 if k == 1 else 0.0
        return x

    both(biped, controller, x0, steps=5, perturbation=kick)


def test_a_bad_backend_is_refused(biped, controller, orbit, gait):
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    with pytest.raises(ParameterError, match="backend"):
        simulate(biped, controller, x0, 1, backend="fortran")


@pytest.mark.slow
def test_a_batch_is_the_walks_one_by_one(robots):
    biped, gait = robots["three_link"]
    controller = FeedbackLinearization(biped, gait)
    x0 = _start(biped, gait)
    rng = np.random.default_rng(11)
    kicks = np.c_[np.zeros((6, 3)), rng.normal(0.0, 0.3, (6, 3))]
    kicks[0] = 0.0
    kicks[1, 3] = -0.9 * x0[3]  # falls
    ref = simulate_batch(biped, controller, x0 + kicks, 5, backend="pinocchio")
    ours = simulate_batch(biped, controller, x0 + kicks, 5, backend="numba", threads=2)
    assert ours.statuses == ref.statuses
    assert ours.messages == ref.messages
    np.testing.assert_array_equal(ours.steps_completed, ref.steps_completed)
    assert not ref.completed[1] and ref.completed[0]
    for name in ("x_minus", "x_plus", "dtheta_minus", "period", "step_length"):
        np.testing.assert_allclose(getattr(ours, name), getattr(ref, name), atol=1e-9)
    done = ref.completed
    np.testing.assert_allclose(ours.end_time[done], ref.end_time[done], atol=1e-9)
    # A fall is seen at an integrator sample: its time to within one step (< 0.05 s here).
    np.testing.assert_allclose(ours.end_time[~done], ref.end_time[~done], atol=0.05)
    # Each batch row is the single walk from that start.
    single = simulate(biped, controller, x0 + kicks[2], 5, backend="numba")
    np.testing.assert_allclose(ours.x_minus[2, : len(single.finished_steps)], single.x_minus())


def test_batch_input_errors(biped, controller):
    with pytest.raises(ParameterError, match="starts"):
        simulate_batch(biped, controller, np.zeros((2, 5)))
    with pytest.raises(ParameterError, match="threads"):
        simulate_batch(biped, controller, np.zeros((2, 6)), threads=0)
    with pytest.raises(ParameterError, match="backend"):
        simulate_batch(biped, controller, np.zeros((2, 6)), backend="gpu")
    with pytest.raises(ParameterError, match="steps"):
        simulate_batch(biped, controller, np.zeros((2, 6)), steps=0)


def test_poincare_analysis_on_the_compiled_backend(biped, controller):
    ref = biped_pin.poincare_analysis(biped, controller)
    ours = biped_pin.poincare_analysis(biped, controller, backend="numba")
    assert ours.converged and ours.stable == ref.stable
    np.testing.assert_allclose(ours.fixed_point, ref.fixed_point, atol=1e-8)
    # Eigenvalues of central differences: equal to the differences' noise.
    np.testing.assert_allclose(np.abs(ours.eigenvalues[0]), np.abs(ref.eigenvalues[0]), atol=1e-6)
    assert ours.period == pytest.approx(ref.period, abs=1e-9)


def test_robustness_studies_on_the_compiled_backend(biped, controller):
    kicks = np.zeros((5, 6))
    kicks[:, 3:] = np.outer(np.linspace(-0.3, 0.3, 5), [1.0, 0.5, -0.5])
    seen = []
    ref = biped_pin.kick_study(biped, controller, kicks, steps=6, workers=1)
    ours = biped_pin.kick_study(
        biped,
        controller,
        kicks,
        steps=6,
        workers=2,
        backend="numba",
        progress=lambda done, total: seen.append((done, total)),
    )
    assert seen[-1] == (5, 5)
    for a, b in zip(ref.trials, ours.trials, strict=True):
        assert (a.status, a.steps_completed, a.converged) == (
            b.status,
            b.steps_completed,
            b.converged,
        )
        np.testing.assert_allclose(b.dtheta_minus, a.dtheta_minus, atol=1e-9)
        assert b.perturbation == a.perturbation
    heavy = {"heavy legs": BipedParameters(leg_mass=6.0)}
    m_ref = biped_pin.mismatch_study(biped, controller, heavy, steps=4, workers=1)
    m_ours = biped_pin.mismatch_study(biped, controller, heavy, steps=4, workers=1, backend="numba")
    np.testing.assert_allclose(
        m_ours.trials[0].dtheta_minus, m_ref.trials[0].dtheta_minus, atol=1e-9
    )
    with pytest.raises(ParameterError, match="backend"):
        biped_pin.kick_study(biped, controller, kicks, backend="cuda")


@pytest.mark.parametrize("backend", ["scipy", "pinocchio"])
def test_ctrl_c_in_the_integrators_right_hand_side_ends_the_walk_at_once(
    biped, gait, controller, orbit, monkeypatch, backend
):
    """SciPy's DOP853 calls the right-hand side from Fortran, and f2py lets the integrator run
    on to its step limit after the call raised (measured: a minute for RABBIT's Poincare walks,
    6006 calls in a bare ode): a Ctrl+C there must end the walk at once and be raised."""
    from biped_pin.walking.backends import fast_path

    calls = []

    def counted(real):
        def rhs(*args):
            calls.append(1)
            if len(calls) == 200:
                raise KeyboardInterrupt
            return real(*args)

        return rhs

    if backend == "scipy":
        monkeypatch.setattr(
            fast_path.CompiledClosedLoop, "rhs", counted(fast_path.CompiledClosedLoop.rhs)
        )
    else:
        monkeypatch.setattr(type(controller), "closed_loop", counted(type(controller).closed_loop))
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    with pytest.raises(KeyboardInterrupt):
        biped_pin.simulate(biped, controller, x0, steps=10, backend=backend)
    assert len(calls) < 220  # the integrator stopped within a step of the interrupt
