"""The backend interface: the registry, each backend's check and control law, a third backend
added as one object, and the default "scipy" backend against the reference.

The control laws are compared with :meth:`FeedbackLinearization.control`, which forms the law
by the explicit inverse of the decoupling matrix (an independent formulation of the closed
loop's exact form that the backends use).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import biped_pin
from biped_pin import FeedbackLinearization, JointPD, simulate
from biped_pin.exceptions import ParameterError
from biped_pin.robot.terrain import Slope
from biped_pin.walking import backends
from biped_pin.walking.backends import (
    DEFAULT_BACKEND,
    Backend,
    backend_names,
    get_backend,
    register_backend,
)
from biped_pin.walking.backends.reference import PINOCCHIO, fast_path_applies
from biped_pin.walking.batch import simulate_batch
from biped_pin.walking.results import SimulationOptions

#: The fast path's right-hand side is the planar tree's, equal to Pinocchio's to round-off
#: (1e-13 on D and h, test_planar_tree.py); over 10 steps the integrator's error control
#: amplifies that to the states below [rad, rad/s] and periods [s] (measured: 6e-14, 8e-15).
FAST_STATE_TOL = 1e-11
FAST_TIME_TOL = 1e-12


def _start(biped, gait):
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    return gait.state(gait.theta_plus, orbit.dtheta_plus)


def test_every_registered_backend_is_a_backend_under_its_name():
    assert DEFAULT_BACKEND == "scipy" and DEFAULT_BACKEND in backend_names()
    for name in backend_names():
        backend = get_backend(name)
        assert isinstance(backend, Backend)
        assert backend.name == name
        assert isinstance(backend.description, str) and backend.description
    assert get_backend(PINOCCHIO) is PINOCCHIO  # an object is taken as it is


@pytest.mark.parametrize("bad", ["fortran", "", 3, None, object()])
def test_an_unknown_backend_is_refused_naming_the_choices(bad):
    with pytest.raises(ParameterError, match="backend must be"):
        get_backend(bad)


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=[pytest.mark.compiled, pytest.mark.slow]) if n == "numba" else n
        for n in backend_names()
    ],
)
def test_each_backends_control_law_is_feedback_linearization(biped, gait, name):
    controller = FeedbackLinearization(biped, gait)
    options = SimulationOptions(scuff_band=biped_pin.hzd.gait.default_scuff_band(biped))
    law = get_backend(name).control_law(biped, controller, options)
    x0 = _start(biped, gait)
    rng = np.random.default_rng(3)
    for kick in rng.normal(0.0, 0.2, (5, 2 * biped.nq)):
        x = x0 + kick
        u, failure = law(x)
        assert failure == ""
        np.testing.assert_allclose(u, controller.control(x).u, rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("name", backend_names())
def test_each_backend_says_before_any_work_what_it_does_not_run(biped, gait, name):
    """The rules live in each backend's check: the compiled one runs feedback linearization on
    flat ground only; the SciPy ones run every controller on every terrain."""
    backend = get_backend(name)
    pd = JointPD(biped, gait)
    slope = SimulationOptions(terrain=Slope(0.02))
    if name == "numba":
        with pytest.raises(ParameterError, match="FeedbackLinearization only"):
            backend.check(biped, pd, SimulationOptions())
        with pytest.raises(ParameterError, match="flat ground only"):
            backend.check(biped, FeedbackLinearization(biped, gait), slope)
    else:
        backend.check(biped, pd, SimulationOptions())
        backend.check(biped, FeedbackLinearization(biped, gait), slope)


@dataclass(frozen=True)
class _Counting:
    """A third backend in a few lines: the reference's walks, counted."""

    calls: list
    name: str = "counting"
    description: str = "the reference, counting its walks"
    parallel: bool = False

    def check(self, biped, controller, options):
        PINOCCHIO.check(biped, controller, options)

    def walk(self, biped, controller, x0, steps, options, perturbation):
        self.calls.append("walk")
        return PINOCCHIO.walk(biped, controller, x0, steps, options, perturbation)

    def walk_batch(self, biped, controller, starts, steps, options, threads):
        self.calls.append("walk_batch")
        return PINOCCHIO.walk_batch(biped, controller, starts, steps, options, threads)

    def control_law(self, biped, controller, options):
        return PINOCCHIO.control_law(biped, controller, options)


def test_a_third_backend_is_one_object_and_one_entry(biped, gait, monkeypatch):
    monkeypatch.setattr(backends, "REGISTRY", dict(backends.REGISTRY))
    counting = _Counting([])
    register_backend(counting)
    assert "counting" in backend_names()
    with pytest.raises(ParameterError, match="already registered"):
        register_backend(counting)
    with pytest.raises(ParameterError, match="implement Backend"):
        register_backend(object())
    controller = FeedbackLinearization(biped, gait)
    x0 = _start(biped, gait)
    walk = simulate(biped, controller, x0, 3, backend="counting")
    ref = simulate(biped, controller, x0, 3, backend="pinocchio")
    assert [s.period for s in walk.steps] == [s.period for s in ref.steps]
    batch = simulate_batch(biped, controller, x0[None, :], 2, backend=counting)
    assert batch.completed.all() and batch.backend == "pinocchio"
    assert counting.calls == ["walk", "walk_batch"]


def test_simulate_validates_before_the_backend_sees_anything(biped, gait, monkeypatch):
    monkeypatch.setattr(backends, "REGISTRY", dict(backends.REGISTRY))
    counting = _Counting([])
    register_backend(counting)
    controller = FeedbackLinearization(biped, gait)
    with pytest.raises(ParameterError, match="steps"):
        simulate(biped, controller, _start(biped, gait), 0, backend="counting")
    with pytest.raises(ParameterError, match="controller must be a Controller"):
        simulate(biped, "fl", _start(biped, gait), 1, backend="counting")
    assert counting.calls == []


def test_the_fast_path_applies_where_it_says(biped, gait, rabbit):
    opts = SimulationOptions()
    fl = FeedbackLinearization(biped, gait)
    assert fast_path_applies(biped, fl, opts)
    assert not fast_path_applies(biped, FeedbackLinearization(biped, gait, u_max=30.0), opts)
    assert not fast_path_applies(biped, JointPD(biped, gait), opts)
    assert not fast_path_applies(biped, fl, SimulationOptions(terrain=Slope(0.02)))
    heavy = biped_pin.ThreeLinkBiped.from_parameters(biped_pin.BipedParameters(leg_mass=6.0))
    assert not fast_path_applies(heavy, fl, opts)  # model mismatch
    # RABBIT's phase variable is a combination of its coordinates: (theta, outputs) are not
    # its coordinates, and the fast path's closed loop assumes they are.
    rgait = biped_pin.rabbit_gait()
    assert not fast_path_applies(rabbit, FeedbackLinearization(rabbit, rgait), opts)


def test_the_default_backend_walks_the_references_walk(biped, gait):
    """The 3-link on the fast path: the same sample counts, first samples, touchdowns and
    endings as Pinocchio's (inner samples sit where the step-size control put them, which
    round-off moves: at about 1e-6 in the states between touchdowns)."""
    controller = FeedbackLinearization(biped, gait)
    x0 = _start(biped, gait)
    ref = simulate(biped, controller, x0, 10, backend="pinocchio")
    ours = simulate(biped, controller, x0, 10)
    assert ours.completed and ref.completed
    assert [len(s.t) for s in ours.steps] == [len(s.t) for s in ref.steps]
    for a, b in zip(ref.steps, ours.steps, strict=True):
        np.testing.assert_allclose(b.x[0], a.x[0], rtol=0, atol=FAST_STATE_TOL)
        np.testing.assert_allclose(b.u[0], a.u[0], rtol=0, atol=1e-9)  # N m
        np.testing.assert_allclose(b.grf[0], a.grf[0], rtol=0, atol=1e-9)  # N
        np.testing.assert_allclose(b.u[-1], a.u[-1], rtol=0, atol=1e-8)  # at the touchdown
        np.testing.assert_allclose(b.x_minus, a.x_minus, rtol=0, atol=FAST_STATE_TOL)
        assert b.period == pytest.approx(a.period, abs=FAST_TIME_TOL)
    fall = x0 + np.r_[np.zeros(biped.nq), -0.8 * x0[biped.nq :]]
    ref = simulate(biped, controller, fall, 3, backend="pinocchio")
    ours = simulate(biped, controller, fall, 3)
    assert ours.status is ref.status and ours.message == ref.message


def test_where_the_fast_path_does_not_apply_the_default_is_the_reference(rabbit):
    gait = biped_pin.rabbit_gait()
    controller = FeedbackLinearization(rabbit, gait)
    x0 = _start(rabbit, gait)
    ref = simulate(rabbit, controller, x0, 2, backend="pinocchio")
    ours = simulate(rabbit, controller, x0, 2)
    for a, b in zip(ref.steps, ours.steps, strict=True):
        np.testing.assert_array_equal(b.x, a.x)
