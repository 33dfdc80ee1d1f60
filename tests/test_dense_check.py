"""The dense check: every constraint on 2001 phases from the dynamics at each phase, against an
independent brute-force evaluation of the same gait."""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin
from biped_pin import GaitProblem
from biped_pin.hzd.problem import GaitDesign

from hzd_reference import independent_orbit_check


@pytest.fixture(scope="module")
def three_link_check(biped, gait, orbit):
    return independent_orbit_check(biped, gait, orbit.dtheta_minus, n_times=2001)


def test_the_shipped_gait_holds_densely(biped, gait):
    dense = biped_pin.dense_check(
        biped_pin.ZeroDynamics(biped, gait), GaitDesign(biped, GaitProblem())
    )
    assert dense.holds, dense.message
    assert dense.samples == 2001 and dense.message == "holds"
    assert dense.violated_phases() == ()


def test_a_tighter_cone_is_violated_where_the_brute_force_says(biped, gait, three_link_check):
    """With mu = 0.2 the shipped gait's stance force leaves the cone; the worst ratio and its
    phase are the brute-force integration's."""
    design = GaitDesign(biped, GaitProblem(mu=0.2))
    dense = biped_pin.dense_check(biped_pin.ZeroDynamics(biped, gait), design)
    assert not dense.holds
    friction = dense.margin("max stance |F_T|/F_N")
    assert not friction.holds and friction.key == "friction"
    grf = three_link_check["grf"]
    ratio = np.abs(grf[:, 0]) / grf[:, 1]
    assert friction.value == pytest.approx(ratio.max(), rel=1e-6)
    worst_s = three_link_check["s"][int(np.argmax(ratio))]
    assert friction.phase == pytest.approx(worst_s, abs=2e-3)
    assert any(abs(s - friction.phase) < 1e-12 for s in dense.violated_phases())
    assert "max stance |F_T|/F_N" in dense.message


def test_joint_limits_are_checked_between_the_points_the_optimizer_uses(biped, gait):
    """A limit the stance hip crosses only between two of the optimizer's 101 phases."""
    zd = biped_pin.ZeroDynamics(biped, gait)
    s = np.linspace(0.0, 1.0, 20001)
    generic = np.array([biped.to_generic(q) for q in zd.surface_configurations(s)])
    hip = generic[:, 1]  # right_hip, the stance leg's
    k = int(np.argmax(hip))
    top = float(hip[k])
    # Just below the peak: crossed in a short stretch around it.
    design = GaitDesign(biped, GaitProblem(joint_limits=(("right_hip", -3.0, top - 1e-5),)))
    dense = biped_pin.dense_check(zd, design)
    margin = dense.margin("right_hip within")
    assert not margin.holds and margin.key == "joint:right_hip"
    assert margin.value == pytest.approx(top, abs=1e-6)
    assert margin.phase == pytest.approx(s[k], abs=1e-3)


def test_no_orbit_fails_the_check_and_says_so(biped):
    """The report's gait has no periodic orbit under the default constraints' start rates."""
    design = GaitDesign(biped, GaitProblem())
    seed = biped_pin.BezierGait.from_seed_vector()
    zd = biped_pin.ZeroDynamics(biped, seed)
    lam, w_minus, _ = biped_pin.hzd.constraints.closed_form_orbit(zd)
    dense = biped_pin.dense_check(zd, design)
    if w_minus > 0:  # it has one: then it fails on its clearance (7.8 mm under the ground)
        assert not dense.holds and "clearance" in dense.message
    else:
        assert not dense.holds and "no periodic orbit" in dense.message
    assert math.isfinite(lam)
