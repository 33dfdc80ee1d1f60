"""The MuJoCo layer: the generated model against the package's, and walks with soft contact.

The model is checked against closed forms (total mass, the base's mass-matrix entries, gravity
on the base) and against Pinocchio's floating model; the walks against the rigid model's
prediction (the zero dynamics' periodic orbit) and the package's impact map. The slow walks run
once per module.
"""

from __future__ import annotations

import itertools
import math
import subprocess
import sys
import textwrap

import numpy as np
import pinocchio as pin
import pytest

import biped_pin
from biped_pin.mujoco import (
    MujocoBiped,
    MujocoChart,
    MujocoOptions,
    crosscheck,
    mjcf,
    mujoco_walk,
)
from biped_pin.mujoco import model as mujoco_model

from conftest import REPO_ROOT

pytestmark = [pytest.mark.mujoco]

mujoco = pytest.importorskip("mujoco")

#: The issue's acceptance bound on the period at a contact time constant of 0.002 s [-].
PERIOD_BOUND = 0.03
#: The swing foot comes down slower than this at touchdown [m/s] (the rigid orbit's: 0.3 m/s).
MAX_TOUCHDOWN_SPEED = 1.0
FAILURES = {
    biped_pin.WalkStatus.FELL,
    biped_pin.WalkStatus.STANCE_FOOT_LIFTED,
    biped_pin.WalkStatus.STANCE_FOOT_SLIPPED,
    biped_pin.WalkStatus.STALLED,
    biped_pin.WalkStatus.INTEGRATION_FAILED,
    biped_pin.WalkStatus.IMPACT_INVALID,
}


DATA = REPO_ROOT / "tests" / "data"


def _robot(name: str) -> biped_pin.PlanarBiped:
    """A shipped robot, the awkward user robot of test_user_robot (origin rotations, joints about
    -y, continuous knees, rotated inertials with products of inertia, a waist), or RABBIT from a
    FROST-style URDF (another user's file)."""
    if name == "awkward":
        return biped_pin.load_robot(DATA / "awkward_biped.urdf", DATA / "awkward_biped.toml")
    if name == "frost_style":
        _, toml = biped_pin.shipped_robot_files("rabbit")
        return biped_pin.load_robot(DATA / "five_link_walker_frost_style.urdf", toml)
    return biped_pin.shipped_robot(name)


@pytest.fixture(scope="module", params=["three_link", "rabbit", "awkward", "frost_style"])
def robot(request) -> biped_pin.PlanarBiped:
    return _robot(request.param)


@pytest.fixture(scope="module", params=["three_link", "rabbit", "frost_style"])
def walker_robot(request) -> tuple[biped_pin.PlanarBiped, biped_pin.BezierGait]:
    """A robot with a gait: the shipped ones, and the FROST-style URDF with RABBIT's gait."""
    gait = biped_pin.shipped_gait("three_link" if request.param == "three_link" else "rabbit")
    return _robot(request.param), gait


@pytest.fixture(scope="module")
def three_link_walk(biped, controller):
    """The shipped 3-link gait, 10 steps, retraction band, contact time constant 0.002 s."""
    options = MujocoOptions(contact_timeconst=0.002, retraction_band=(0.4, 0.6))
    return mujoco_walk(biped, controller, steps=10, options=options)


@pytest.fixture(scope="module")
def rabbit_walk(rabbit):
    """RABBIT's shipped gait, 10 steps, no retraction band."""
    gait = biped_pin.rabbit_gait()
    controller = biped_pin.FeedbackLinearization(rabbit, gait)
    options = MujocoOptions(contact_timeconst=0.002, retraction_band=None)
    return mujoco_walk(rabbit, controller, steps=10, options=options), gait


# ------------------------------------------------------------------------------- the model
def test_model_check_passes_on_every_shipped_robot(robot):
    mjb = MujocoBiped(robot)
    check = mjb.check
    assert check.samples >= 3
    assert check.bias <= 1e-9 and check.feet <= 1e-9
    assert check.mass_matrix <= check.tolerance
    assert check.tolerance <= 1e-8  # the floor's share is tiny against the robot's inertia


def test_model_against_closed_forms(robot):
    """Total mass, the base's translational mass-matrix entries and gravity on the base, from the
    URDF's masses alone (independent of both engines' algorithms)."""
    mjb = MujocoBiped(robot)
    m = mjb.model
    mass = sum(i.mass for i in robot.urdf.inertials.values())
    assert np.isclose(m.body_mass.sum(), mass, rtol=1e-12)
    data = mujoco.MjData(m)
    data.qpos[:] = mjb.qpos_of(
        robot.floating_state(robot.standing_configuration(0.2), [0.0] * robot.nq)[0]
    )
    mujoco.mj_forward(m, data)
    M = np.zeros((m.nv, m.nv))
    mujoco_model._full_mass_matrix(mujoco, m, data, M)
    x, z = mjb.base_dof[:2]
    assert np.isclose(M[x, x], mass, rtol=1e-12) and np.isclose(M[z, z], mass, rtol=1e-12)
    assert abs(M[x, z]) < 1e-12
    assert np.isclose(data.qfrc_bias[z], mass * robot.gravity, rtol=1e-12)
    assert abs(data.qfrc_bias[x]) < 1e-9


def test_inertia_floor_only_where_the_urdf_has_none(biped, rabbit):
    """RABBIT's URDF gives every moment about the hinge axis: nothing is added; the 3-link
    biped's point masses get the floor, and the mass-matrix difference it causes stays within
    the floor's bound."""
    assert MujocoBiped(rabbit).check.inertia_added == 0.0
    floor = 1e-6
    check = MujocoBiped(biped, MujocoOptions(inertia_floor=floor)).check
    bodies = sum(1 for i in biped.urdf.inertials.values() if i.inertia[1][1] < floor)
    assert np.isclose(check.inertia_added, bodies * floor, rtol=1e-12)
    assert 0.0 < check.mass_matrix <= check.tolerance


def test_a_model_that_disagrees_is_refused(biped, monkeypatch):
    real = mujoco_model._mjcf

    def heavier_hip(b, o):
        text, added = real(b, o)
        return text.replace('mass="15.0"', 'mass="15.1"'), added

    monkeypatch.setattr(mujoco_model, "_mjcf", heavier_hip)
    with pytest.raises(biped_pin.ModelError, match="disagrees with the package"):
        MujocoBiped(biped)


def test_mjcf_is_generated_from_the_urdf(rabbit):
    text = mjcf(rabbit, MujocoOptions(contact_timeconst=0.005, mu=0.8))
    for joint in rabbit.description.joint_names:
        assert f'name="{joint}" type="hinge"' in text
    assert 'solref="0.005 1.0"' in text and 'friction="0.8 0 0"' in text
    assert text.count('type="sphere"') == 2  # the two feet are the only colliding geoms


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"contact_timeconst": 1e-4}, "twice the time step"),
        ({"contact_timeconst": -1.0}, "contact_timeconst"),
        ({"integrator": "leapfrog"}, "integrator"),
        ({"retraction_band": (0.7, 0.3)}, "retraction_band"),
        ({"retraction_band": "sometimes"}, "retraction_band"),
        ({"contact_impedance": (0.9, 1.5, 0.001)}, "contact_impedance"),
        ({"mu": float("nan")}, "mu"),
        ({"inertia_floor": 0.0}, "inertia_floor"),
        ({"min_hip_height": 1.5}, "fraction"),
    ],
)
def test_bad_options_are_refused(fields, match):
    with pytest.raises(biped_pin.ParameterError, match=match):
        MujocoOptions(**fields)


def test_the_retraction_band_follows_the_legs(biped, rabbit):
    assert MujocoOptions().band_for(biped) == biped_pin.STRAIGHT_LEG_SCUFF_BAND
    assert MujocoOptions().band_for(rabbit) is None
    assert MujocoOptions(retraction_band=None).band_for(biped) is None


def test_state_round_trip_in_the_package_coordinates(walker_robot):
    """A state written into MuJoCo and read back in the package's coordinates, with either leg
    in stance, is the same; the stance foot is where the package's model puts it."""
    robot, _ = walker_robot
    mjb = MujocoBiped(robot)
    chart = MujocoChart(mjb)
    rng = np.random.default_rng(3)
    x = np.r_[robot.standing_configuration(0.2), rng.uniform(-1, 1, robot.nq)]
    data = mujoco.MjData(mjb.model)
    for stance in (0, 1):
        qpos, qvel = mjb.state_of(x, foot_at=(0.3, 0.0), mirrored=bool(stance))
        data.qpos[:], data.qvel[:] = qpos, qvel
        mujoco.mj_forward(mjb.model, data)
        assert np.allclose(chart.state(data, stance), x, atol=1e-12)
        foot = data.site_xpos[mjb.foot_sites[stance]]
        assert np.allclose(foot[[0, 2]], (0.3, 0.0), atol=1e-12)
        # The stance foot is still: its velocity from MuJoCo's Jacobian is zero.
        jac = np.zeros((3, mjb.model.nv))
        mujoco.mj_jacSite(mjb.model, data, jac, None, mjb.foot_sites[stance])
        assert np.abs(jac @ data.qvel).max() < 1e-12


@pytest.mark.parametrize("name", ["three_link", "rabbit"])
def test_foot_contact_forces_are_the_constraint_force(name):
    """The chart's world force on each foot, applied at its contact point through MuJoCo's own
    Jacobian, is the generalized constraint force MuJoCo solved for (another formulation of the
    same force: it checks which foot, the sign and the contact frame); the feet carry the
    weight."""
    robot = _robot(name)
    mjb = MujocoBiped(robot)
    chart = MujocoChart(mjb)
    m = mjb.model
    data = mujoco.MjData(m)
    sink = 0.2 * mjb.options.foot_radius  # both feet pressed into the ground [m]
    x = np.r_[robot.standing_configuration(0.3), np.zeros(robot.nq)]
    data.qpos[:], data.qvel[:] = mjb.state_of(x, foot_at=(0.0, -sink))
    mujoco.mj_forward(m, data)
    force, touching = np.zeros((2, 2)), [False, False]
    chart.contacts(data, force, touching)
    assert touching == [True, True]
    expected = np.zeros(m.nv)
    jac = np.zeros((3, m.nv))
    for i in range(data.ncon):
        con = data.contact[i]
        foot = [g for g in (con.geom1, con.geom2) if g in mjb.foot_geoms]
        assert len(foot) == 1  # the feet touch only the ground
        leg = mjb.foot_geoms.index(foot[0])
        mujoco.mj_jac(m, data, jac, None, con.pos, m.geom_bodyid[foot[0]])
        expected += jac.T @ np.array([force[leg, 0], 0.0, force[leg, 1]])
    scale = robot.total_mass * robot.gravity
    assert np.abs(data.qfrc_constraint - expected).max() < 1e-9 * scale
    assert force[:, 1].min() > 0.0  # pushing up on both feet
    chart.contacts(mujoco.MjData(m), force, touching)  # no contacts: zeroed
    assert touching == [False, False] and not force.any()


def test_without_mujoco_the_package_imports_and_says_what_to_install():
    code = textwrap.dedent(
        """
        import sys
        sys.modules["mujoco"] = None  # as if it were not installed
        import biped_pin, biped_pin.mujoco, biped_pin.cli
        try:
            biped_pin.mujoco.MujocoBiped(biped_pin.ThreeLinkBiped())
        except biped_pin.DependencyError as exc:
            print("refused:", exc)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO_ROOT, check=True
    ).stdout
    assert "refused:" in out and "pip install 'biped-pin[mujoco]'" in out


# --------------------------------------------------------------------------------- walking
@pytest.mark.slow
def test_shipped_gait_walks_10_steps_within_3_percent_of_the_prediction(
    three_link_walk, orbit, biped
):
    walk = three_link_walk
    assert walk.completed, walk.message
    assert len(walk.finished_steps) == 10
    for step in walk.finished_steps:
        assert abs(step.period / orbit.period - 1.0) < PERIOD_BOUND, step.index
        assert abs(step.speed / orbit.speed - 1.0) < PERIOD_BOUND, step.index
        assert step.scuffs == 0  # the band keeps the legs' crossing off the ground
        assert step.stance_slip < walk.options.max_slip
    # The legs alternate: every touchdown moves the stance to the other physical leg.
    assert [s.stance_leg for s in walk.steps] == [k % 2 for k in range(10)]


#: Step 0 starts on the rigid orbit and has no MuJoCo impact: over its first STANCE_WINDOW of the
#: orbit's period the MuJoCo walk follows the package's pinned-foot simulation to the contact's
#: compliance (the foot sinks a fraction of a millimetre and slips), up to just before touchdown.
#: Measured: 2.0e-3 rad and 3.7e-3 rad/s (3-link at 0.50 m/s), 5.3e-3 rad and 5.7e-2 rad/s
#: (RABBIT at 0.70 m/s; its 0.27 m/s gait before 0.3: 1.0e-3 rad, 1.1e-2 rad/s). A sign or
#: relabelling error parts them by tenths of a radian.
STANCE_WINDOW = 0.8  # of the period [-]
STANCE_Q_BOUND = 1e-2  # rad
STANCE_DQ_BOUND = 0.1  # rad/s


def _stance_gap(biped, controller, walk) -> tuple[float, float]:
    """Largest |q| and |dq| differences of step 0 against the package's rigid simulation."""
    orbit = biped_pin.ZeroDynamics(biped, controller.gait).periodic_orbit()
    x0 = controller.gait.state(controller.gait.theta_plus, orbit.dtheta_plus)
    rigid = biped_pin.simulate(biped, controller, x0, steps=1).steps[0]
    step = walk.steps[0]
    keep = step.t <= STANCE_WINDOW * orbit.period
    ref = np.column_stack([np.interp(step.t[keep], rigid.t, col) for col in rigid.x.T])
    gap = np.abs(step.x[keep] - ref)
    return float(gap[:, : biped.nq].max()), float(gap[:, biped.nq :].max())


def test_stance_phase_follows_the_pinned_model(three_link_walk, biped, controller, rabbit_walk):
    """A sign or relabelling error in reading the state or applying the torques would part the
    two at once; the soft contact parts them by the compliance only."""
    walk, gait = rabbit_walk
    rabbit = biped_pin.rabbit()
    for robot, ctrl, w in (
        (biped, controller, three_link_walk),
        (rabbit, biped_pin.FeedbackLinearization(rabbit, gait), walk),
    ):
        q_gap, dq_gap = _stance_gap(robot, ctrl, w)
        assert q_gap < STANCE_Q_BOUND and dq_gap < STANCE_DQ_BOUND, (q_gap, dq_gap)


def test_touchdown_state_and_impulse_against_the_rigid_impact(three_link_walk, biped):
    """x_minus has the swing foot at the ground (the package's kinematics, independent of
    MuJoCo's), and the impulse over the compression (touchdown until the foot stops sinking, as
    the rigid impact ends when it has stopped) is the rigid impact's plus the weight carried
    meanwhile. Measured: within 4.4 % (normal) and 4.5 % (tangential); the end of the
    compression falls on one tick or the next, about 0.4 N s apart."""
    dt = three_link_walk.options.timestep
    for step in three_link_walk.finished_steps:
        foot = biped.swing_foot_position(step.x_minus[:3])
        assert abs(foot[1]) < dt * MAX_TOUCHDOWN_SPEED  # within one tick of descent
        rigid = step.rigid_impact.impulse
        weight = biped.total_mass * biped.gravity * step.impact_duration
        assert np.isclose(step.impulse[1], rigid[1] + weight, rtol=0.06)
        assert np.isclose(step.impulse[0], rigid[0], rtol=0.06)
        assert 0.0 < step.impact_ratio < 1.0  # the impact slows the stance leg down


def test_walk_record_is_consistent(three_link_walk, biped, controller):
    walk = three_link_walk
    steps = walk.finished_steps
    # Each step starts where the previous one touched down; the times add up.
    for a, b in itertools.pairwise(steps):
        assert np.isclose(b.start_time, a.start_time + a.period, atol=1e-9)
        assert np.isclose(b.stance_foot_x, a.stance_foot_x + a.step_length, atol=2e-3)
    assert walk.ticks * walk.options.timestep >= sum(s.period for s in steps)
    result = walk.as_walk_result(biped, controller)
    assert isinstance(result, biped_pin.WalkResult) and result.completed
    assert np.isclose(result.average_speed, walk.average_speed)


def test_rabbit_walks_10_steps_without_a_retraction_band(rabbit_walk, rabbit):
    walk, gait = rabbit_walk
    orbit = biped_pin.ZeroDynamics(rabbit, gait).periodic_orbit()
    assert walk.completed, walk.message
    assert len(walk.finished_steps) == 10
    for step in walk.finished_steps:
        assert abs(step.period / orbit.period - 1.0) < PERIOD_BOUND, step.index


def test_a_users_urdf_walks_in_mujoco():
    """RABBIT from a FROST-style URDF (a user's file) walks RABBIT's gait: two steps."""
    robot, gait = _robot("frost_style"), biped_pin.rabbit_gait()
    controller = biped_pin.FeedbackLinearization(robot, gait)
    walk = mujoco_walk(robot, controller, steps=2)
    assert walk.completed, walk.message
    orbit = biped_pin.ZeroDynamics(robot, gait).periodic_orbit()
    assert abs(walk.finished_steps[0].period / orbit.period - 1.0) < PERIOD_BOUND


def test_the_reports_gait_fails_with_a_status(biped):
    """The report's gait and controller values (section V): the stance foot does not hold."""
    rep = biped_pin.report_walk(biped, steps=1)
    walk = mujoco_walk(
        biped, rep.controller, rep.x_plus, steps=10, options=MujocoOptions(retraction_band=None)
    )
    assert walk.status in FAILURES, walk.message
    assert walk.failed_step == 0
    assert walk.failed_time < 0.2
    assert walk.peak_torque > biped.params.max_torque  # far beyond the motors' limit


def test_inputs_are_not_mutated_and_the_model_is_reusable(biped, controller, orbit, gait):
    mjb = MujocoBiped(biped)
    contype = mjb.model.geom_contype.copy()
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    kept = x0.copy()
    walk = mujoco_walk(biped, controller, x0, steps=1, options=mjb.options, model=mjb)
    assert walk.completed
    assert np.array_equal(x0, kept)
    assert np.array_equal(mjb.model.geom_contype, contype)
    with pytest.raises(biped_pin.ParameterError, match="model must be"):
        mujoco_walk(biped, controller, x0, 1, MujocoOptions(mu=0.9), model=mjb)


@pytest.mark.parametrize("steps", [0, -1, 1.5, True])
def test_bad_steps_are_refused(biped, controller, steps):
    with pytest.raises(biped_pin.ParameterError, match="steps"):
        mujoco_walk(biped, controller, steps=steps)


@pytest.mark.compiled
@pytest.mark.slow
def test_compiled_controller_is_the_controller(walker_robot):
    """The numba backend's controller gives the package's controller's torques, and a walk on it
    takes the same steps."""
    robot, gait = walker_robot
    controller = biped_pin.FeedbackLinearization(robot, gait)
    mjb = MujocoBiped(robot)
    from biped_pin.mujoco.walk import _Walker

    compiled = _Walker(robot, controller, mjb, mjb.options, "numba").control
    rng = np.random.default_rng(5)
    orbit = biped_pin.ZeroDynamics(robot, gait).periodic_orbit()
    for s in (0.1, 0.5, 0.9):
        x = gait.state(gait.theta_plus + s * gait.delta_theta, orbit.dtheta_plus)
        x = x + rng.uniform(-0.05, 0.05, x.size)
        reference = controller.closed_loop(x)[1]
        assert np.allclose(compiled(x), reference, rtol=1e-9, atol=1e-9 * np.abs(reference).max())
    if robot.source.endswith("three_link_biped.urdf"):
        a = mujoco_walk(robot, controller, steps=1, model=mjb, options=mjb.options)
        b = mujoco_walk(robot, controller, steps=1, model=mjb, options=mjb.options, backend="numba")
        assert a.steps[0].period == b.steps[0].period
        assert np.allclose(a.steps[0].x_plus, b.steps[0].x_plus, atol=1e-9)
    with pytest.raises(biped_pin.ParameterError, match="backend"):
        mujoco_walk(robot, controller, steps=1, backend="fortran")


def test_crosscheck_sweep_orders_by_stiffness(biped, controller):
    """Two short walks: a softer contact loses more at the impact (the rigid one least)."""
    check = crosscheck(biped, controller, (0.002, 0.02), steps=2)
    assert check.completed
    stiff, soft = check.points
    assert soft.impact_ratio < stiff.impact_ratio < check.prediction.impact_gain
    assert "rigid" in check.table() and "T = 0.02 s" in check.steps_table()
    with pytest.raises(biped_pin.ParameterError, match="time constant"):
        crosscheck(biped, controller, (0.002, -1.0), steps=1)


def test_pinocchio_floating_model_is_the_reference(biped):
    """The check's reference is Pinocchio's own CRBA on the package's floating model."""
    mjb = MujocoBiped(biped)
    qf, _, _ = biped.floating_state(biped.standing_configuration(0.3), np.zeros(3))
    data = mujoco.MjData(mjb.model)
    data.qpos[:] = mjb.qpos_of(qf)
    mujoco.mj_forward(mjb.model, data)
    M = np.zeros((mjb.model.nv, mjb.model.nv))
    mujoco_model._full_mass_matrix(mujoco, mjb.model, data, M)
    ref = pin.crba(biped.model, biped.model.createData(), qf)
    ref = np.triu(ref) + np.triu(ref, 1).T
    ref = ref[np.ix_(mjb.pinocchio_v, mjb.pinocchio_v)]
    assert np.abs(M - ref).max() <= mjb.check.tolerance * np.abs(ref).max()


def test_the_ground_follows_the_terrain_and_a_slope_gait_walks_on_it(biped):
    """A gait designed for a 1-degree downhill walks down MuJoCo's tilted plane within 3 % of
    the predicted period; the ground's geoms are where the terrain says."""
    a = math.radians(-1.0)
    design = biped_pin.optimize_gait(biped, biped_pin.GaitProblem(ground_slope=a))
    options = MujocoOptions(terrain=biped_pin.Slope(a))
    assert 'euler="0 ' in mjcf(biped, options)
    fl = biped_pin.FeedbackLinearization(biped, design.gait)
    walk = mujoco_walk(biped, fl, steps=3, options=options)
    assert walk.status == biped_pin.WalkStatus.COMPLETED
    for step in walk.steps:
        assert abs(step.period / design.orbit.period - 1.0) < 0.03
    ledge = MujocoOptions(terrain=biped_pin.Ledge(1.0, -0.02))
    model = mujoco.MjModel.from_xml_string(mjcf(biped, ledge))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    top = []
    for k in range(model.ngeom):
        if model.geom_type[k] == mujoco.mjtGeom.mjGEOM_BOX:
            top.append(float(data.geom_xpos[k][2] + model.geom_size[k][2]))
    r = ledge.foot_radius
    assert sorted(top) == pytest.approx([-0.02 - r, -r], abs=1e-12)


def test_a_controller_other_than_feedback_linearization_walks_in_mujoco(biped):
    gait = biped_pin.default_gait()
    walk = mujoco_walk(biped, biped_pin.JointPD(biped, gait), steps=2)
    assert walk.status == biped_pin.WalkStatus.COMPLETED
    with pytest.raises(biped_pin.ParameterError, match="numba backend runs"):
        mujoco_walk(biped, biped_pin.JointPD(biped, gait), steps=1, backend="numba")
