"""Bezier gaits: validation, phase, the constraint surface, impact invariance, the report's seed.

References written here: the phase and output formulas of CONVENTIONS.md evaluated with
``math.comb`` sums, finite differences along q1, the relabel matrix R, and the swing-foot height
``r cos q1 - r cos(q1 + q2)`` (r = 1 m).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import biped_pin
from biped_pin import BezierGait, GaitError, impact_invariance_residual

R = np.array([[1.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, -1.0, 1.0]])
LEG_LENGTH = 1.0
# The report's optimum f (equation 73) with the sign of f1 restored, written out independently.
F_REPORT = (-0.2819, -1.8221, 0.0414, 0.3391, 0.5341, 2.6617, 2.4783, 2.3184)


def h_ref(alpha: np.ndarray, s: float) -> np.ndarray:
    order = alpha.shape[1] - 1
    return sum(
        alpha[:, k] * math.comb(order, k) * s**k * (1 - s) ** (order - k) for k in range(order + 1)
    )


def dh_ref(alpha: np.ndarray, s: float) -> np.ndarray:
    """d/ds of the Bernstein sum, differentiated by hand."""
    order = alpha.shape[1] - 1
    total = np.zeros(2)
    for k in range(order + 1):
        c = math.comb(order, k)
        term = 0.0
        if k > 0:
            term += k * s ** (k - 1) * (1 - s) ** (order - k)
        if k < order:
            term -= (order - k) * s**k * (1 - s) ** (order - k - 1)
        total += alpha[:, k] * c * term
    return total


def swing_height(q: np.ndarray) -> float:
    return LEG_LENGTH * math.cos(q[0]) - LEG_LENGTH * math.cos(q[0] + q[1])


@pytest.fixture(scope="module")
def gait() -> BezierGait:
    rng = np.random.default_rng(5)
    alpha = np.array([[-0.4, -0.3, 0.0, 0.3, 0.4], [2.9, 3.0, 3.1, 3.05, 3.2]])
    alpha += rng.normal(0.0, 0.02, alpha.shape)
    return BezierGait(alpha, theta_plus=0.2, theta_minus=-0.2)


def random_invariant_inputs(order: int, seed: int):
    rng = np.random.default_rng(seed)
    q1m = rng.uniform(-0.35, -0.15)
    q3m = math.pi + rng.uniform(-0.2, 0.2)
    last = np.array([-2.0 * q1m, q3m])
    first = (R @ np.r_[q1m, last])[1:]
    interior = np.column_stack(
        [first + k / order * (last - first) for k in range(2, order)]
    ) + rng.normal(0.0, 0.05, (2, order - 2))
    return q1m, interior, last


# ------------------------------------------------------------------------------ validation
GOOD_ALPHA = np.array([[-0.4, -0.3, 0.0, 0.3, 0.4], [2.9, 3.0, 3.1, 3.05, 3.2]])


def test_alpha_rows_must_match_the_output_map():
    """Any number of outputs, but as many rows as the output map has outputs."""
    assert BezierGait(np.ones((4, 5)), 0.2, -0.2).outputs.outputs == ("q2", "q3", "q4", "q5")
    omap = biped_pin.OutputMap(("a", "b", "c"), (1.0, 0.0, 0.0), 0.0, ("b", "c"))
    with pytest.raises(GaitError, match="3 rows but the output map has 2 outputs"):
        BezierGait(np.ones((3, 5)), 0.2, -0.2, outputs=omap)


@pytest.mark.parametrize(
    "alpha",
    [
        np.ones(5),  # 1-D
        np.ones((2, 3)),  # order 2 < 3
        np.ones((2, 1)),  # order 0
        np.ones((2, 5, 1)),  # 3-D
        [[1.0, 2.0, 3.0, 4.0], [1.0, 2.0]],  # ragged
        [["a", "b", "c", "d"], ["a", "b", "c", "d"]],  # not numeric
    ],
    ids=["1d", "order2", "order0", "3d", "ragged", "letters"],
)
def test_bad_alpha_shape_or_type(alpha):
    with pytest.raises(GaitError, match=r"alpha|order"):
        BezierGait(alpha, 0.2, -0.2)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_alpha(bad):
    alpha = GOOD_ALPHA.copy()
    alpha[1, 2] = bad
    with pytest.raises(GaitError, match="non-finite"):
        BezierGait(alpha, 0.2, -0.2)


def test_equal_q1_plus_and_minus():
    with pytest.raises(GaitError, match="differ"):
        BezierGait(GOOD_ALPHA, 0.2, 0.2)


@pytest.mark.parametrize("bad", ["abc", None, [0.1, 0.2], object(), math.nan, math.inf])
@pytest.mark.parametrize("which", ["theta_plus", "theta_minus"])
def test_non_numeric_or_non_finite_q1(which, bad):
    kwargs = {"theta_plus": 0.2, "theta_minus": -0.2, which: bad}
    with pytest.raises(GaitError, match=which):
        BezierGait(GOOD_ALPHA, **kwargs)


@pytest.mark.parametrize("bad", ["0.2", True], ids=["numeric-string", "bool"])
def test_string_or_bool_q1_is_rejected(bad):
    with pytest.raises(GaitError, match="theta_plus"):
        BezierGait(GOOD_ALPHA, bad, -0.2)


def test_alpha_of_numeric_strings_is_rejected():
    with pytest.raises(GaitError, match="alpha"):
        BezierGait(GOOD_ALPHA.astype(str), 0.2, -0.2)


def test_metadata_must_be_a_dict():
    with pytest.raises(GaitError, match="metadata"):
        BezierGait(GOOD_ALPHA, 0.2, -0.2, metadata=[("a", 1)])


def test_alpha_is_read_only_copy():
    source = GOOD_ALPHA.copy()
    gait = BezierGait(source, 0.2, -0.2)
    assert not gait.alpha.flags.writeable
    with pytest.raises(ValueError):
        gait.alpha[0, 0] = 1.0
    assert not np.shares_memory(gait.alpha, source)
    source[:] = 99.0  # mutate the caller's array after construction
    np.testing.assert_array_equal(gait.alpha, GOOD_ALPHA)
    np.testing.assert_allclose(gait.h(0.0), GOOD_ALPHA[:, 0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        gait.theta_plus = 0.3  # type: ignore[misc]


def test_list_alpha_and_integer_q1_are_converted():
    gait = BezierGait(GOOD_ALPHA.tolist(), 1, -1)
    assert gait.alpha.dtype == np.float64
    assert isinstance(gait.theta_plus, float)
    assert gait.theta_plus == 1.0
    assert gait.order == 4
    assert gait.delta_theta == -2.0


def test_metadata_is_copied():
    meta = {"a": 1}
    gait = BezierGait(GOOD_ALPHA, 0.2, -0.2, metadata=meta)
    meta["a"] = 2
    assert gait.metadata == {"a": 1}
    assert gait.with_metadata(b=3).metadata == {"a": 1, "b": 3}
    assert gait.metadata == {"a": 1}


# ---------------------------------------------------------------------------------- phase
def test_phase_endpoints_and_linearity(gait):
    assert gait.phase_of_theta(gait.theta_plus) == 0.0
    assert gait.phase_of_theta(gait.theta_minus) == 1.0
    assert gait.phase([gait.theta_plus, 0.3, 3.0]) == 0.0
    assert gait.phase(np.array([gait.theta_minus, -1.0, 2.0])) == 1.0
    t = np.random.default_rng(1).uniform(-0.5, 1.5, 20)
    q1 = gait.theta_plus + t * (gait.theta_minus - gait.theta_plus)
    np.testing.assert_allclose(gait.phase_of_theta(q1), t, rtol=0, atol=1e-14)


def test_phase_of_configurations(gait):
    rng = np.random.default_rng(2)
    qs = rng.uniform(-1, 1, (7, 3))
    s = gait.phase(qs)
    assert isinstance(s, np.ndarray)
    assert s.shape == (7,)
    expected = (qs[:, 0] - 0.2) / (-0.2 - 0.2)
    np.testing.assert_allclose(s, expected, rtol=0, atol=1e-15)
    one = gait.phase(qs[3])
    assert isinstance(one, float)
    assert one == pytest.approx(expected[3], abs=1e-15)
    # the phase depends on q1 only
    assert gait.phase(qs[3] + [0.0, 0.5, -0.5]) == one


def test_phase_rejects_wrong_shape(gait):
    with pytest.raises(biped_pin.StateError):
        gait.phase(np.zeros(2))
    with pytest.raises(biped_pin.StateError):
        gait.phase(np.zeros((4, 2)))


# ------------------------------------------------------------------- constraint surface
def test_h_matches_bernstein_sum(gait):
    for s in np.linspace(0, 1, 9):
        np.testing.assert_allclose(gait.h(s), h_ref(gait.alpha, s), rtol=0, atol=1e-13)
        np.testing.assert_allclose(gait.dh(s), dh_ref(gait.alpha, s), rtol=0, atol=1e-12)


def test_configuration_on_surface(gait):
    for q1 in np.linspace(gait.theta_plus, gait.theta_minus, 11):
        q = gait.configuration(q1)
        assert q.shape == (3,)
        assert q[0] == q1
        s = (q1 - gait.theta_plus) / (gait.theta_minus - gait.theta_plus)
        np.testing.assert_allclose(q[1:], h_ref(gait.alpha, s), rtol=0, atol=1e-13)
        y, dy = gait.outputs_of(np.r_[q, gait.velocity(q1, -1.3)])
        np.testing.assert_allclose(y, 0.0, atol=1e-14)
        np.testing.assert_allclose(dy, 0.0, atol=1e-13)


def test_configuration_and_velocity_of_arrays(gait):
    q1 = np.linspace(gait.theta_plus, gait.theta_minus, 6)
    dq1 = np.linspace(-0.5, -2.0, 6)
    qs = gait.configuration(q1)
    assert qs.shape == (6, 3)
    vs = gait.velocity(q1, dq1)
    assert vs.shape == (6, 3)
    for i in range(6):
        np.testing.assert_allclose(qs[i], gait.configuration(q1[i]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(vs[i], gait.velocity(q1[i], dq1[i]), rtol=0, atol=1e-15)
    vs_scalar_rate = gait.velocity(q1, -0.7)
    assert vs_scalar_rate.shape == (6, 3)
    np.testing.assert_allclose(vs_scalar_rate[2], gait.velocity(q1[2], -0.7), atol=1e-15)


def test_velocity_scalar_q1_array_rate(gait):
    dq1 = np.array([-0.5, -1.0, -2.0])
    v = gait.velocity(0.0, dq1)
    assert v.shape == (3, 3)
    np.testing.assert_allclose(v[1], gait.velocity(0.0, -1.0), atol=1e-15)


def test_velocity_is_derivative_of_configuration(gait):
    # Central difference of the polynomial path q(q1) = [q1, h((q1 - q1+) / delta)]: truncation
    # d^2/6 |q'''| |dq1| with |q'''| = |h'''| / |delta|^3 <= M(M-1)(M-2) 8 max|alpha| / 0.4^3
    # ~ 1e4, so <= 3e-7 at d = 1e-5; rounding eps 3.2 / d |dq1| ~ 1e-10. Tolerance 1e-6 still
    # resolves the O(0.1..1) errors of a wrong chain-rule factor (e.g. a missing 1 / delta).
    d = 1e-5
    for q1 in np.linspace(0.18, -0.18, 7):
        for dq1 in (-0.4, -1.7):
            fd = (gait.configuration(q1 + d) - gait.configuration(q1 - d)) / (2 * d) * dq1
            np.testing.assert_allclose(gait.velocity(q1, dq1), fd, rtol=0, atol=1e-6)
            assert gait.velocity(q1, dq1)[0] == dq1


def test_outputs_against_formula(gait):
    rng = np.random.default_rng(4)
    for _ in range(10):
        x = np.r_[rng.uniform(-0.2, 0.2), rng.uniform(-0.5, 0.5), rng.uniform(2.5, 3.5)]
        x = np.r_[x, rng.uniform(-2, 2, 3)]
        s = (x[0] - 0.2) / (-0.4)
        y, dy = gait.outputs_of(x)
        np.testing.assert_allclose(y, x[1:3] - h_ref(gait.alpha, s), rtol=0, atol=1e-13)
        np.testing.assert_allclose(
            dy, x[4:6] - dh_ref(gait.alpha, s) / (-0.4) * x[3], rtol=0, atol=1e-12
        )


def test_state_and_pre_impact_state(gait):
    x = gait.state(0.05, -1.1)
    np.testing.assert_array_equal(x, np.r_[gait.configuration(0.05), gait.velocity(0.05, -1.1)])
    xm = gait.pre_impact_state(-1.3)
    a, M, delta = gait.alpha, gait.order, gait.theta_minus - gait.theta_plus
    np.testing.assert_allclose(xm[:3], np.r_[gait.theta_minus, a[:, M]], rtol=0, atol=1e-15)
    expected_rates = -1.3 * M * (a[:, M] - a[:, M - 1]) / delta
    np.testing.assert_allclose(xm[3:], np.r_[-1.3, expected_rates], rtol=0, atol=1e-13)


# ---------------------------------------------------------------------- impact invariance
INVARIANT_CASES = [(order, seed) for order in (3, 4, 5, 6) for seed in (0, 1, 2)]


@pytest.mark.parametrize(("order", "seed"), INVARIANT_CASES)
def test_impact_invariant_gait(biped, order, seed):
    q1m, interior, last = random_invariant_inputs(order, seed)
    gait = BezierGait.impact_invariant(biped, q1m, interior, last, metadata={"seed": seed})
    assert gait.order == order
    assert gait.metadata["seed"] == seed
    # The builder records its design model, so that gait.save(path) knows it.
    assert gait.designed_for == biped.params
    assert set(gait.metadata) == {"seed", "model"}
    q_minus = np.r_[q1m, last]
    q_plus = R @ q_minus
    # The construction keeps the given coefficients and relabels the touchdown posture.
    assert gait.theta_minus == q1m
    assert gait.theta_plus == pytest.approx(-q1m, abs=1e-15)
    assert gait.theta_plus == pytest.approx(q_plus[0], abs=1e-15)
    np.testing.assert_array_equal(gait.alpha[:, 2:order], interior)
    np.testing.assert_array_equal(gait.alpha[:, order], last)
    np.testing.assert_allclose(gait.alpha[:, 0], q_plus[1:], rtol=0, atol=1e-15)
    assert abs(swing_height(q_minus)) < 1e-12

    delta = gait.theta_minus - gait.theta_plus
    rates = np.r_[np.linspace(-3.0, -0.3, 28), np.random.default_rng(seed).uniform(-3, -0.3, 12)]
    for dq1m in rates:
        x_minus = gait.pre_impact_state(dq1m)
        x_plus = biped.impact_map(x_minus).x_plus
        assert abs(x_plus[0] - gait.theta_plus) <= 1e-12
        y, dy = gait.outputs_of(x_plus)
        assert np.abs(y).max() <= 1e-9
        assert np.abs(dy).max() <= 1e-9
        # The same conditions written out: q_b+ = alpha_0 and dq_b+ = dq1+ h'(0) / delta.
        np.testing.assert_allclose(x_plus[1:3], gait.alpha[:, 0], rtol=0, atol=1e-9)
        slope0 = order * (gait.alpha[:, 1] - gait.alpha[:, 0]) / delta
        np.testing.assert_allclose(x_plus[4:6], x_plus[3] * slope0, rtol=0, atol=1e-9)
        assert x_plus[3] < 0.0  # the robot keeps walking toward +x

    residual = impact_invariance_residual(biped, gait)
    assert residual.is_invariant(1e-9)
    assert residual.max_abs <= 1e-9


def test_perturbed_invariant_gait_is_not_invariant(biped):
    """The checks above can fail: moving alpha_1 breaks the velocity condition."""
    q1m, interior, last = random_invariant_inputs(4, 0)
    good = BezierGait.impact_invariant(biped, q1m, interior, last)
    alpha = good.alpha.copy()
    alpha[:, 1] += [0.02, -0.03]
    bad = BezierGait(alpha, good.theta_plus, good.theta_minus)
    x_plus = biped.impact_map(bad.pre_impact_state(-1.0)).x_plus
    y, dy = bad.outputs_of(x_plus)
    np.testing.assert_allclose(y, 0.0, atol=1e-12)  # positions still match
    delta = bad.theta_minus - bad.theta_plus
    expected_dy = -x_plus[3] * 4 * np.array([0.02, -0.03]) / delta
    np.testing.assert_allclose(dy, expected_dy, rtol=1e-9)
    residual = impact_invariance_residual(biped, bad)
    assert not residual.is_invariant(1e-6)
    np.testing.assert_allclose(residual.velocity_jump, -dy, rtol=1e-9)  # unit rate dq1- = 1


def test_impact_invariant_swing_foot_off_ground(biped):
    q1m, interior, last = random_invariant_inputs(4, 3)
    for shift in (0.05, -0.05):
        off = last.copy()
        off[0] = -2.0 * q1m + shift
        with pytest.raises(GaitError, match="ground"):
            BezierGait.impact_invariant(biped, q1m, interior, off)


@pytest.mark.parametrize(
    "interior",
    [np.zeros((2, 0)), np.full((1, 3), 3.0), np.full(3, 3.0), [[3.0, 3.0], ["a", 3.0]]],
    ids=["order2", "1x3", "odd-flat", "letters"],
)
def test_impact_invariant_bad_interior_raises(biped, interior):
    q1m, _, last = random_invariant_inputs(4, 0)
    with pytest.raises(GaitError, match="interior"):
        BezierGait.impact_invariant(biped, q1m, interior, last)


@pytest.mark.parametrize("shape", [(3, 2), (4, 1), (4,)])
def test_impact_invariant_wrong_interior_shape_raises(biped, shape):
    q1m, _, last = random_invariant_inputs(4, 0)
    interior = np.full(shape, 3.0)
    with pytest.raises(GaitError, match="interior"):
        BezierGait.impact_invariant(biped, q1m, interior, last)


@pytest.mark.parametrize(
    "last", [[0.4, 3.1, 0.0], [0.4], [[0.4, 3.1], [0.4, 3.1]], ["a", 3.1], [np.nan, 3.1]]
)
def test_impact_invariant_bad_last_raises(biped, last):
    _, interior, _ = random_invariant_inputs(4, 0)
    with pytest.raises(GaitError):
        BezierGait.impact_invariant(biped, -0.2, interior, last)


def test_impact_invariant_non_finite_interior_and_q1(biped):
    q1m, interior, last = random_invariant_inputs(4, 0)
    bad = interior.copy()
    bad[0, 1] = np.nan
    with pytest.raises(GaitError, match="interior"):
        BezierGait.impact_invariant(biped, q1m, bad, last)
    with pytest.raises(GaitError, match="theta_minus"):
        BezierGait.impact_invariant(biped, "x", interior, last)
    with pytest.raises(GaitError, match="theta_minus"):
        BezierGait.impact_invariant(biped, math.nan, interior, last)


# -------------------------------------------------------------------- the report's seed
def test_report_seed_vector_value():
    assert biped_pin.REPORT_SEED_VECTOR == F_REPORT


def test_from_seed_vector_layout():
    gait = BezierGait.from_seed_vector()
    f1, f2, f3, f4, f5, f6, f7, f8 = F_REPORT
    np.testing.assert_array_equal(gait.alpha[0], [-f5, -f4, f3, f4, f5])
    np.testing.assert_array_equal(gait.alpha[1], [-f8 + 2 * f6, -f7 + 2 * f6, f6, f7, f8])
    assert gait.theta_minus == f1
    assert gait.theta_plus == -f1
    assert gait.order == 4
    assert gait.metadata["dtheta_minus"] == f2


def test_from_seed_vector_custom():
    f = np.random.default_rng(9).uniform(-1, 1, 8)
    gait = BezierGait.from_seed_vector(f)
    np.testing.assert_array_equal(gait.alpha[0], [-f[4], -f[3], f[2], f[3], f[4]])
    np.testing.assert_array_equal(
        gait.alpha[1], [-f[7] + 2 * f[5], -f[6] + 2 * f[5], f[5], f[6], f[7]]
    )
    assert (gait.theta_plus, gait.theta_minus) == (-f[0], f[0])


def test_from_seed_vector_residual(biped):
    gait = BezierGait.from_seed_vector()
    f1, _, _, _, f5, f6, _, f8 = F_REPORT
    residual = impact_invariance_residual(biped, gait)
    q_minus = np.array([f1, f5, f8])  # h(1) = alpha[:, M] = [f5, f8]
    q_plus = R @ q_minus
    alpha3_0 = -f8 + 2 * f6
    torso_jump = q_minus[2] - q_minus[1] - alpha3_0  # (R q-)_3 - alpha3[0]
    assert torso_jump == pytest.approx(-1.2207, abs=1e-12)
    np.testing.assert_allclose(
        residual.output_jump, [q_plus[1] - (-f5), q_plus[2] - alpha3_0], rtol=0, atol=1e-12
    )
    assert residual.output_jump[0] == pytest.approx(0.0, abs=1e-12)
    assert residual.output_jump[1] == pytest.approx(-1.22, abs=0.005)
    assert residual.theta_jump == pytest.approx(q_plus[0] - (-f1), abs=1e-12)
    height_end = swing_height(q_minus)
    assert height_end == pytest.approx(-7.8e-3, abs=1e-4)
    assert residual.swing_height_end == pytest.approx(height_end, abs=1e-12)
    height_start = swing_height(np.array([-f1, -f5, alpha3_0]))
    assert residual.swing_height_start == pytest.approx(height_start, abs=1e-12)
    assert not residual.is_invariant(1e-3)
    assert residual.max_abs == pytest.approx(
        max(abs(torso_jump), *np.abs(residual.velocity_jump)), abs=1e-12
    )


@pytest.mark.parametrize(
    "f",
    [F_REPORT[:7], (*F_REPORT, 0.0), (), [[*F_REPORT]], (*F_REPORT[:7], math.nan)],
    ids=["7", "9", "empty", "2d", "nan"],
)
def test_from_seed_vector_bad_length(f):
    with pytest.raises(GaitError, match="8 finite entries"):
        BezierGait.from_seed_vector(f)


@pytest.mark.parametrize("f", [("a",) * 8, [*F_REPORT[:7], [1.0, 2.0]]], ids=["letters", "ragged"])
def test_from_seed_vector_non_numeric(f):
    with pytest.raises(GaitError):
        BezierGait.from_seed_vector(f)
