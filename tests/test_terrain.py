"""Ground profiles: their closed forms, the simulator on them (a zero-height profile equals flat
ground, touchdowns on a slope lie on it, forces read in the ground's frame against the robot's
own dynamics), the impact on tilted ground against a KKT solve with the tilted contact, a step
up's riser as a trip, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin
from biped_pin import Flat, Ledge, Profile, Slope, WalkStatus, simulate

from symbolic_reference import derive


@pytest.fixture(scope="module")
def walker():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    return biped, biped_pin.FeedbackLinearization(biped, gait), x0, orbit


def test_profiles_in_closed_form():
    a = math.radians(3.0)
    s = Slope(a)
    assert s.height(2.0) == pytest.approx(2.0 * math.tan(a)) and s.slope(-1.0) == math.tan(a)
    t, n = s.frame(0.3)
    np.testing.assert_allclose(t, [math.cos(a), math.sin(a)], atol=1e-15)
    np.testing.assert_allclose(n, [-math.sin(a), math.cos(a)], atol=1e-15)
    assert s.in_frame(0.0, np.array([0.0, 1.0])) == pytest.approx((math.sin(a), math.cos(a)))
    ledge = Ledge(1.0, -0.03)
    assert ledge.height(0.999) == 0.0 and ledge.height(1.0) == -0.03
    assert ledge.edge_between(0.9, 1.1) and not ledge.edge_between(1.1, 1.3)
    p = Profile((0.5, 1.0), (0.0, 0.01, -0.02))
    assert [p.height(x) for x in (0.2, 0.7, 3.0)] == [0.0, 0.01, -0.02]
    assert Flat().flat and not s.flat and Flat().in_frame(1.0, np.array([3.0, 4.0])) == (3.0, 4.0)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Slope(math.radians(40)), "angle"),
        (lambda: Slope(float("nan")), "angle"),
        (lambda: Ledge(-1.0, 0.01), "at must be > 0"),
        (lambda: Profile((1.0, 0.5), (0.0, 0.1, 0.2)), "increasing"),
        (lambda: Profile((1.0,), (0.0,)), "one more value"),
        (lambda: Profile((1.0,), (0.1, 0.2)), "heights\\[0\\]"),
        (lambda: biped_pin.SimulationOptions(terrain="flat"), "terrain must be a Terrain"),
        (lambda: biped_pin.SimulationOptions(terrain=Slope(0.01), guard="phase"), "guard='foot'"),
    ],
)
def test_bad_terrain_is_refused(make, match):
    with pytest.raises(biped_pin.ParameterError, match=match):
        make()


def test_a_profile_of_zero_heights_walks_as_flat_ground(walker):
    """The terrain code path (clearance, frames, riser checks) with nothing to do."""
    biped, fl, x0, _ = walker
    flat = simulate(biped, fl, x0, 3)
    level = simulate(biped, fl, x0, 3, terrain=Profile((0.3, 0.9), (0.0, 0.0, 0.0)))
    assert level.status == flat.status == WalkStatus.COMPLETED
    for a, b in zip(flat.steps, level.steps, strict=True):
        np.testing.assert_allclose(b.x_plus, a.x_plus, rtol=0, atol=1e-12)
        assert b.period == pytest.approx(a.period, abs=1e-12)


def test_touchdowns_on_a_slope_lie_on_it_and_forces_are_read_in_its_frame(walker):
    biped, fl, x0, _ = walker
    a = math.radians(-0.5)
    walk = simulate(biped, fl, x0, 4, terrain=Slope(a))
    assert walk.status == WalkStatus.COMPLETED
    n = biped.nq
    for step, after in zip(walk.steps, walk.steps[1:], strict=False):
        foot = biped.swing_foot_position(step.x_minus[:n])  # relative to the stance foot
        X, Z = step.stance_foot_x + foot[0], step.stance_foot_z + foot[1]
        assert pytest.approx(X * math.tan(a), abs=1e-9) == Z  # on the slope
        assert after.stance_foot_x == pytest.approx(X, abs=1e-12)
        assert after.stance_foot_z == pytest.approx(Z, abs=1e-9)
    t, nrm = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    step = walk.steps[1]
    for x, u, grf in zip(step.x[::7], step.u[::7], step.grf[::7], strict=True):
        st = biped.stance_dynamics(x[:n], x[n:])
        ddq = np.linalg.solve(st.D, biped.input_matrix @ u - st.h)
        world = st.grf_matrix @ ddq + st.grf_bias
        np.testing.assert_allclose(grf, [t @ world, nrm @ world], rtol=1e-9, atol=1e-9)


def test_the_impact_on_tilted_ground_against_a_tilted_kkt_solve(walker):
    """The sticking foot's KKT system with its contact rows along the slope's tangent and
    normal: its impulse is the package's impulse read in the slope's frame."""
    biped = walker[0]
    sym = derive()
    rng = np.random.default_rng(5)
    for alpha in (math.radians(-4.0), math.radians(2.5)):
        terrain = Slope(alpha)
        R = np.array([[math.cos(alpha), math.sin(alpha)], [-math.sin(alpha), math.cos(alpha)]])
        for _ in range(5):
            q1 = rng.uniform(0.15, 0.35)
            x = np.r_[q1, -2.0 * q1, rng.uniform(np.pi - 0.4, np.pi + 0.4), rng.uniform(-2, 2, 3)]
            De, E = sym.De(*x[:3]), R @ sym.E(*x[:3])  # tilted contact rows
            K = np.zeros((7, 7))
            K[:5, :5], K[:5, 5:], K[5:, :5] = De, -E.T, E
            sol = np.linalg.solve(K, np.r_[De @ np.r_[x[3:], 0.0, 0.0], 0.0, 0.0])
            impulse = biped.impact_map(x).impulse
            np.testing.assert_allclose(terrain.in_frame(0.0, impulse), sol[5:], atol=1e-9)


def test_a_step_up_higher_than_the_swing_foot_is_a_trip_on_its_riser(walker):
    biped, fl, x0, orbit = walker
    walk = simulate(biped, fl, x0, 5, terrain=Ledge(2.5 * orbit.step_length, 0.03))
    assert walk.status == WalkStatus.FELL and "riser" in walk.message


def test_a_small_step_down_is_walked_and_lands_on_the_lower_level(walker):
    biped, fl, x0, orbit = walker
    at = 2.5 * orbit.step_length
    walk = simulate(biped, fl, x0, 5, terrain=Ledge(at, -0.002))
    assert walk.status == WalkStatus.COMPLETED
    assert [s.stance_foot_z for s in walk.steps] == [
        (-0.002 if s.stance_foot_x >= at else 0.0) for s in walk.steps
    ]
    assert any(s.stance_foot_z < 0 for s in walk.steps)


def test_the_compiled_backend_refuses_uneven_ground(walker):
    biped, fl, x0, _ = walker
    with pytest.raises(biped_pin.ParameterError, match="flat ground only"):
        simulate(biped, fl, x0, 1, terrain=Slope(0.01), backend="numba")


@pytest.mark.parametrize("text", ["slope:abc", "ledge:-1:0.1", "hill:3", "slope:40", "flat:1"])
def test_the_cli_refuses_a_bad_terrain_with_exit_2(text, tmp_path, capsys):
    from biped_pin.cli import main

    assert main(["walk", "--terrain", text, "--out", str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--terrain" in err[0]


def test_the_cli_walks_a_slope(tmp_path, capsys):
    from biped_pin.cli import main

    code = main(
        ["walk", "--terrain", "slope:-0.5", "--steps", "2", "--no-figures", "--no-html", "--json",
         "--out", str(tmp_path / "w")]
    )  # fmt: skip
    assert code == 0
    assert '"completed"' in capsys.readouterr().out


def test_analyze_refuses_uneven_ground(capsys):
    from biped_pin.cli import main

    assert main(["analyze", "--terrain", "slope:1"]) == 2
    assert "flat ground" in capsys.readouterr().err


def test_a_gait_designed_for_a_downhill_slope_walks_its_orbit_there():
    """The optimizer on a 1-degree downhill slope: the walk on that slope repeats the zero
    dynamics' fixed point at every touchdown (and the same gait on level ground leaves it)."""
    biped = biped_pin.ThreeLinkBiped()
    a = math.radians(-1.0)
    result = biped_pin.optimize_gait(biped, biped_pin.GaitProblem(ground_slope=a))
    assert result.success, result.message
    assert result.gait.metadata["ground_slope"] == a
    gait = result.gait
    fl = biped_pin.FeedbackLinearization(biped, gait)
    x0 = gait.state(gait.theta_plus, result.orbit.dtheta_plus)
    walk = simulate(biped, fl, x0, 5, terrain=Slope(a))
    assert walk.status == WalkStatus.COMPLETED
    np.testing.assert_allclose(
        [s.dtheta_minus for s in walk.steps], result.orbit.dtheta_minus, rtol=0, atol=1e-6
    )
    foot = biped.swing_foot_position(gait.configuration(gait.theta_minus))
    assert foot[1] == pytest.approx(foot[0] * math.tan(a), abs=1e-9)  # lands on the slope
    level = simulate(biped, fl, x0, 5)  # the same gait on level ground: off its orbit
    assert abs(level.steps[-1].dtheta_minus - result.orbit.dtheta_minus) > 1e-3


def test_a_slope_beyond_the_limit_is_refused_by_the_optimizer():
    with pytest.raises(biped_pin.ParameterError, match="ground_slope"):
        biped_pin.GaitProblem(ground_slope=1.0)


def test_the_replay_carries_the_ground_and_draws_it(walker, tmp_path):
    from biped_pin.views.visualization import export_walk_html, replay_frames

    biped, fl, x0, orbit = walker
    ledge = Ledge(2.5 * orbit.step_length, -0.004)
    walk = simulate(biped, fl, x0, 4, terrain=ledge)
    frames = replay_frames(biped, walk)
    assert frames.terrain == ledge
    page = export_walk_html(biped, walk, tmp_path / "ledge.html")  # draws a slab per level
    assert page.stat().st_size > 0


def test_a_ledges_pieces_are_the_profile_of_the_same_ground():
    ledge = Ledge(0.7, -0.03)
    profile = Profile(*ledge.pieces())
    assert profile.pieces() == ((0.7,), (0.0, -0.03))
    for x in (-1.0, 0.0, 0.69, 0.7, 0.71, 5.0):
        assert profile.height(x) == ledge.height(x)
