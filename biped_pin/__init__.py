"""biped-pin: Hybrid Zero Dynamics walking for planar bipeds, with Pinocchio dynamics.

The data flows one way: URDF -> model -> gait -> controller -> simulation -> analysis -> plots.

The names below are imported from their modules on first use (:mod:`biped_pin._lazy`), so that
``import biped_pin`` and ``biped-pin --help`` do not load Pinocchio, numba, CasADi and SciPy
until something needs them.
"""

from __future__ import annotations

from ._lazy import lazy_exports
from ._version import __version__ as __version__

_lazy_all, __getattr__ = lazy_exports(
    __name__,
    {
        ".exceptions": (
            "BipedError",
            "BipedWarning",
            "DependencyError",
            "GaitError",
            "ModelError",
            "ParameterError",
            "StateError",
            "UnlimitedJointWarning",
        ),
        ".hzd.bezier": ("",),  # the module itself, as biped_pin.bezier
        ".hzd.dense_check": (
            "DenseCheck",
            "DenseMargin",
            "dense_check",
        ),
        ".hzd.gait": (
            "KNEED_LEG_SCUFF_BAND",
            "REPORT_SEED_VECTOR",
            "STRAIGHT_LEG_SCUFF_BAND",
            "BezierGait",
            "InvarianceResidual",
            "OutputMap",
            "default_scuff_band",
            "impact_invariance_residual",
        ),
        ".hzd.gait_io": (
            "default_gait",
            "default_gait_path",
            "design_robot",
            "load_gait",
            "rabbit_gait",
            "robot_mismatch",
            "save_gait",
            "shipped_gait",
        ),
        ".hzd.hybrid_gait": (
            "GAIT_TYPES",
            "CollocationResult",
            "CollocationSettings",
            "DomainGait",
            "HybridGait",
            "collocate_gait",
        ),
        ".hzd.hybrid_io": (
            "load_any_gait",
            "load_hybrid_gait",
            "save_hybrid_gait",
            "shipped_hybrid_gait",
        ),
        ".hzd.optimization": (
            "ConstraintValue",
            "GaitDesign",
            "GaitOptimizationResult",
            "GaitProblem",
            "IterationReport",
            "evaluate_gait_constraints",
            "solve_gait",
        ),
        ".hzd.zero_dynamics": (
            "PeriodicOrbit",
            "ZeroDynamics",
        ),
        ".robot.description": (
            "Chart",
            "FootPoint",
            "JointLimit",
            "Leg",
            "PhaseVariable",
            "RobotDescription",
        ),
        ".robot.flight": (
            "angular_momentum",
            "com_state",
            "flight_acceleration",
            "flight_acceleration_map",
            "flight_impact",
        ),
        ".robot.impact": ("ImpactResult",),
        ".robot.model": (
            "PlanarBiped",
            "StanceDynamics",
            "load_robot",
        ),
        ".robot.motors": (
            "Drive",
            "Motor",
            "MotorSpec",
        ),
        ".robot.parameters": (
            "STANDARD_GRAVITY",
            "BipedParameters",
        ),
        ".robot.robots": (
            "ROBOTS",
            "ThreeLinkBiped",
            "rabbit",
            "shipped_robot",
        ),
        ".robot.terrain": (
            "Flat",
            "Ledge",
            "Profile",
            "Slope",
            "Terrain",
        ),
        ".robot.writers": (
            "RabbitParameters",
            "rabbit_description",
            "rabbit_urdf",
            "shipped_robot_files",
            "shipped_urdf_path",
            "three_link_description",
            "three_link_urdf",
            "write_robot",
            "write_three_link_urdf",
        ),
        ".walking.analysis": (
            "Analysis",
            "analyze",
        ),
        ".walking.backends": ("BACKENDS",),
        ".walking.batch": (
            "BatchResult",
            "simulate_batch",
        ),
        ".walking.clf_qp": (
            "ClfQp",
            "ClfQpSettings",
            "QpSolution",
        ),
        ".walking.controller": (
            "REPORT_GAINS",
            "Controller",
            "ControlOutput",
            "FeedbackLinearization",
        ),
        ".walking.design": (
            "WalkCheck",
            "optimize_gait",
            "verify_walk",
        ),
        ".walking.distributed": (
            "RunOptions",
            "distribute",
        ),
        ".walking.library": (
            "GaitLibrary",
            "LibraryEntry",
            "SpeedChangeWalk",
            "build_library",
            "library_mismatch",
            "load_library",
            "save_library",
            "speed_grid",
            "walk_speed_schedule",
        ),
        ".walking.pd": ("JointPD",),
        ".walking.poincare": (
            "PhasePortrait",
            "PoincareResult",
            "phase_portrait",
            "poincare_analysis",
            "return_map",
        ),
        ".walking.robustness": (
            "BasinResult",
            "MismatchStudy",
            "PerturbationStudy",
            "Trial",
            "basin_of_attraction",
            "kick_study",
            "mismatch_study",
        ),
        ".walking.run_design": (
            "RunningAnalysis",
            "RunningDesign",
            "analyze_running",
            "optimize_running_gait",
        ),
        ".walking.run_regulation": (
            "PeriodUpdateDesign",
            "design_period_update",
        ),
        ".walking.run_update": ("PeriodUpdate",),
        ".walking.running": (
            "RunResult",
            "RunningController",
            "RunningPoincare",
            "running_poincare",
            "simulate_running",
        ),
        ".walking.seed": (
            "ReportWalk",
            "SeedGaitAnalysis",
            "analyze_seed_gait",
            "report_pre_impact_state",
            "report_walk",
        ),
        ".walking.simulation": (
            "SimulationOptions",
            "Step",
            "WalkResult",
            "WalkSeries",
            "WalkStatus",
            "simulate",
        ),
        ".walking.studies": (
            "LedgeResult",
            "TerrainStudy",
            "TorqueLimitStudy",
            "largest_ledge",
            "terrain_study",
            "torque_limit_study",
        ),
    },
)

__all__ = sorted(["__version__", *_lazy_all], key=lambda s: (not s.isupper(), s))


def __dir__() -> list[str]:
    """The public names, imported or not yet, and the module ``bezier`` (PEP 562)."""
    return [*__all__, "bezier"]
