"""The period update of a running gait designed from its rigid step map, and proven stable.

:func:`design_period_update` linearizes the rigid closed loop's step map at its fixed point in
the post-impact state ``x`` and in the flight's touchdown coefficients ``a`` (central
differences, as :func:`~biped_pin.walking.running.running_poincare`), and the step's period
likewise:

    x_{k+1} = x* + P_x dx_k + P_a da_k,        T_k = T* + T_x dx_k + T_a da_k.

A shift of the touchdown posture changes this step's period (``T_a``) and, through the next
post-impact state, the next one's far more (``T_x P_a``): the shift's direction is the steepest
one of both, ``d = G / |G|`` with ``G = T_a + T_x P_a``. With ``P_beta = P_a d`` and
``T_beta = T_a d`` the update (:class:`~biped_pin.walking.run_update.PeriodUpdate`) makes the
loop linear in ``(dx, z, beta)``:

    e_k = T_x dx_k + T_beta beta_k
    dx_{k+1} = P_x dx_k + P_beta beta_k
    z_{k+1} = z_k - k_i e_k
    beta_{k+1} = z_k - (k_i + k_p) e_k

and it is stable when every eigenvalue of that matrix is inside the unit circle. Without gains
given, they are those of the smallest spectral radius on a grid scaled by the two-step
sensitivity ``|G|`` [s/rad].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._repr import compact_repr
from .._validation import positive
from ..codec import to_json
from ..exceptions import GaitError, ParameterError
from ..hzd.hybrid_gait import HybridGait
from .run_update import MAX_FLIGHT_SHIFT, PeriodUpdate
from .running import (
    DEFAULT_MU,
    FD_STEP,
    POINCARE_ATOL,
    POINCARE_RTOL,
    RunningController,
    RunningPoincare,
    running_poincare,
    simulate_running,
)

__all__ = [
    "INTEGRAL_GRID",
    "PROPORTIONAL_GRID",
    "PeriodUpdateDesign",
    "augmented_matrix",
    "design_period_update",
]

#: Candidate gains times the two-step sensitivity |G| [-]: integral gains (positive) and
#: proportional ones (either sign, and none), log-spaced.
INTEGRAL_GRID = np.logspace(-3.0, 0.5, 60)
PROPORTIONAL_GRID = np.r_[-np.logspace(-3.0, 0.5, 30)[::-1], 0.0, np.logspace(-3.0, 0.5, 30)]


@dataclass(frozen=True)
class PeriodUpdateDesign:
    """A :class:`~biped_pin.walking.run_update.PeriodUpdate` and the proof that it is stable.

    Attributes:
        update: the designed update.
        poincare: the rigid closed loop's Poincare analysis without the update.
        period_sensitivity: ``T_beta``, the step's period's change per radian of shift
            [s/rad].
        two_step_sensitivity: ``|G|``, this step's and the next one's [s/rad].
        period_gradient: ``T_x``, the period's change per post-impact state [s per rad, rad/s].
        shift_response: ``P_beta``, the next post-impact state's change per radian of shift
            [rad/rad, rad/s per rad].
        eigenvalues: the augmented loop's eigenvalues [-], largest modulus first.
        spectral_radius: the largest modulus.
        stable: every eigenvalue inside the unit circle.
    """

    update: PeriodUpdate
    poincare: RunningPoincare = field(repr=False)
    period_sensitivity: float
    two_step_sensitivity: float
    period_gradient: np.ndarray = field(repr=False)
    shift_response: np.ndarray = field(repr=False)
    eigenvalues: np.ndarray = field(repr=False)
    spectral_radius: float
    stable: bool

    def __post_init__(self) -> None:
        for name in ("period_gradient", "shift_response", "eigenvalues"):
            a = np.array(getattr(self, name))
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    def __repr__(self) -> str:
        return compact_repr(self)

    def to_dict(self) -> dict:
        """The figures as JSON-ready values."""
        return to_json(
            {
                **self.update.to_dict(),
                "period_sensitivity": self.period_sensitivity,
                "two_step_sensitivity": self.two_step_sensitivity,
                "spectral_radius": self.spectral_radius,
                "eigenvalue_moduli": np.abs(self.eigenvalues),
                "stable": self.stable,
                "spectral_radius_without": self.poincare.spectral_radius,
            }
        )


def augmented_matrix(
    jacobian: np.ndarray,
    shift_response: np.ndarray,
    gradient: np.ndarray,
    sensitivity: float,
    integral_gain: float,
    proportional_gain: float,
) -> np.ndarray:
    """The linearized step map of ``(dx, z, beta)`` under the update with these gains [rad/s]
    (the module's equations)."""
    n = jacobian.shape[0]
    ki, kp = integral_gain, proportional_gain
    error = np.r_[gradient, 0.0, sensitivity]  # e_k as a row on (dx, z, beta)
    A = np.zeros((n + 2, n + 2))
    A[:n, :n] = jacobian
    A[:n, n + 1] = shift_response
    A[n] = -ki * error
    A[n, n] += 1.0
    A[n + 1] = -(ki + kp) * error
    A[n + 1, n] += 1.0
    return A


def _same_loop(poincare: RunningPoincare, ctrl: RunningController, mu: float) -> bool:
    other = poincare.controller
    return (
        other is not None
        and other.gait is ctrl.gait
        and other.biped is ctrl.biped
        and (other.kp, other.kd) == (ctrl.kp, ctrl.kd)
        and np.array_equal(other.flight_alpha, ctrl.flight_alpha)
        and poincare.mu == mu
    )


def design_period_update(
    biped,
    gait: HybridGait,
    controller: RunningController | None = None,
    gains: tuple[float, float] | None = None,
    max_shift: float = MAX_FLIGHT_SHIFT,
    mu: float = DEFAULT_MU,
    fd_step: float = FD_STEP,
    poincare: RunningPoincare | None = None,
) -> PeriodUpdateDesign:
    """Design the period update of a running gait and prove the updated loop stable.

    Args:
        biped: the robot.
        gait: the running gait.
        controller: its :class:`~biped_pin.walking.running.RunningController` (None: the
            default gains).
        gains: the update's ``(k_i, k_p)`` [rad/s] (None: the smallest spectral radius on
            :data:`INTEGRAL_GRID` x :data:`PROPORTIONAL_GRID`, over ``|G|``).
        max_shift: the shift's bound [rad].
        mu: friction coefficient of the simulated steps [-].
        fd_step: central-difference step [rad, rad/s].
        poincare: the closed loop's :func:`~biped_pin.walking.running.running_poincare` with
            this controller and ``mu``, if already computed (None: computed here).

    Returns:
        The :class:`PeriodUpdateDesign` (``stable`` says whether the proof holds).

    Raises:
        ParameterError: for bad arguments, or a ``poincare`` of another loop.
        GaitError: for a gait that is not a running gait of this robot, or when the Poincare
            map fails, a step of the linearization falls or the period does not depend on the
            touchdown posture.
    """
    ctrl = RunningController(biped, gait) if controller is None else controller
    if not isinstance(ctrl, RunningController) or ctrl.gait is not gait:
        raise ParameterError("controller must be a RunningController of this gait")
    h = positive(fd_step, "fd_step", "rad, rad/s")
    mu = positive(mu, "mu", "-")
    base = ctrl.flight_alpha
    if gains is not None and not (isinstance(gains, (tuple, list)) and len(gains) == 2):
        raise ParameterError(f"gains must be a pair (k_i, k_p) [rad/s], got {gains!r}")
    # The gains and bound checked before the differences are paid for.
    PeriodUpdate(base, np.ones(base.shape[0]), 1.0, *(gains or (0.0, 0.0)), max_shift)
    if poincare is None:
        poincare = running_poincare(biped, gait, ctrl, fd_step=h, mu=mu)
    elif not isinstance(poincare, RunningPoincare):
        raise ParameterError(f"poincare must be a RunningPoincare, got {type(poincare).__name__}")
    elif not _same_loop(poincare, ctrl, mu):
        raise ParameterError(
            "poincare is not this controller's and mu's map (its gains, flight coefficients "
            "or friction differ): the linearization would be another loop's"
        )
    x = poincare.fixed_point

    def step(z: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, float]:
        run = simulate_running(
            biped, gait, x0=z, steps=1, controller=ctrl.with_flight_alpha(alpha), mu=mu,
            rtol=POINCARE_RTOL, atol=POINCARE_ATOL, record=False,
        )  # fmt: skip
        if run.status != "completed":
            raise GaitError(f"the period update's linearization fell: {run.message}")
        return run.steps[0].touchdown_plus, run.steps[0].period

    m, n2 = base.shape[0], x.size
    P_a, T_a = np.empty((n2, m)), np.empty(m)
    for i in range(m):
        e = np.zeros_like(base)
        e[i, -1] = h
        (p_hi, t_hi), (p_lo, t_lo) = step(x, base + e), step(x, base - e)
        P_a[:, i], T_a[i] = (p_hi - p_lo) / (2 * h), (t_hi - t_lo) / (2 * h)
    T_x = np.empty(n2)
    for i in range(n2):
        e = np.zeros(n2)
        e[i] = h
        T_x[i] = (step(x + e, base)[1] - step(x - e, base)[1]) / (2 * h)
    G = T_a + T_x @ P_a  # this step's period and the next one's, per coefficient
    norm = float(np.linalg.norm(G))
    if not norm > 0.0:
        raise GaitError("the period does not depend on the flight's touchdown posture")
    direction = G / norm
    P_beta, T_beta = P_a @ direction, float(T_a @ direction)

    def radius(ki: float, kp: float) -> tuple[float, np.ndarray]:
        A = augmented_matrix(poincare.jacobian, P_beta, T_x, T_beta, ki, kp)
        eig = np.linalg.eigvals(A)
        eig = eig[np.argsort(-np.abs(eig), kind="stable")]
        return float(np.abs(eig[0])), eig

    if gains is None:
        pairs = [(ki / norm, kp / norm) for ki in INTEGRAL_GRID for kp in PROPORTIONAL_GRID]
        ki, kp = pairs[int(np.argmin([radius(*pair)[0] for pair in pairs]))]
    else:
        ki, kp = gains
    update = PeriodUpdate(base, direction, poincare.period, ki, kp, max_shift)  # validates
    rho, eig = radius(update.integral_gain, update.proportional_gain)
    return PeriodUpdateDesign(
        update=update,
        poincare=poincare,
        period_sensitivity=T_beta,
        two_step_sensitivity=norm,
        period_gradient=T_x,
        shift_response=P_beta,
        eigenvalues=eig,
        spectral_radius=rho,
        stable=rho < 1.0,
    )
