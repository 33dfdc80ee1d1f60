"""biped-pin: Hybrid Zero Dynamics walking for planar bipeds, with Pinocchio dynamics.

The data flows one way: URDF -> model -> gait -> controller -> simulation -> analysis -> plots.
"""

from __future__ import annotations

from ._version import __version__
from .exceptions import (
    BipedError,
    BipedWarning,
    DependencyError,
    GaitError,
    ModelError,
    ParameterError,
    StateError,
    UnlimitedJointWarning,
)
from .hzd import bezier  # noqa: F401  (biped_pin.bezier: the module, kept out of __all__)
from .hzd.dense_check import DenseCheck, DenseMargin, dense_check
from .hzd.gait import (
    KNEED_LEG_SCUFF_BAND,
    REPORT_SEED_VECTOR,
    STRAIGHT_LEG_SCUFF_BAND,
    BezierGait,
    InvarianceResidual,
    OutputMap,
    default_scuff_band,
    impact_invariance_residual,
)
from .hzd.gait_io import (
    default_gait,
    default_gait_path,
    design_robot,
    load_gait,
    rabbit_gait,
    robot_mismatch,
    save_gait,
    shipped_gait,
)
from .hzd.optimization import (
    ConstraintValue,
    GaitDesign,
    GaitOptimizationResult,
    GaitProblem,
    IterationReport,
    evaluate_gait_constraints,
    solve_gait,
)
from .hzd.zero_dynamics import PeriodicOrbit, ZeroDynamics
from .robot.description import Chart, FootPoint, JointLimit, Leg, PhaseVariable, RobotDescription
from .robot.impact import ImpactResult
from .robot.model import PlanarBiped, StanceDynamics, load_robot
from .robot.motors import Drive, Motor, MotorSpec
from .robot.parameters import STANDARD_GRAVITY, BipedParameters
from .robot.robots import ROBOTS, ThreeLinkBiped, rabbit, shipped_robot
from .robot.terrain import Flat, Ledge, Profile, Slope, Terrain
from .robot.writers import (
    RabbitParameters,
    rabbit_description,
    rabbit_urdf,
    shipped_robot_files,
    shipped_urdf_path,
    three_link_description,
    three_link_urdf,
    write_robot,
    write_three_link_urdf,
)
from .walking.analysis import Analysis, analyze
from .walking.backends import BACKENDS
from .walking.batch import BatchResult, simulate_batch
from .walking.clf_qp import ClfQp, ClfQpSettings, QpSolution
from .walking.controller import REPORT_GAINS, Controller, ControlOutput, FeedbackLinearization
from .walking.design import WalkCheck, optimize_gait, verify_walk
from .walking.distributed import RunOptions, distribute
from .walking.library import (
    GaitLibrary,
    LibraryEntry,
    SpeedChangeWalk,
    build_library,
    library_mismatch,
    load_library,
    save_library,
    speed_grid,
    walk_speed_schedule,
)
from .walking.pd import JointPD
from .walking.poincare import (
    PhasePortrait,
    PoincareResult,
    phase_portrait,
    poincare_analysis,
    return_map,
)
from .walking.robustness import (
    BasinResult,
    MismatchStudy,
    PerturbationStudy,
    Trial,
    basin_of_attraction,
    kick_study,
    mismatch_study,
)
from .walking.seed import (
    ReportWalk,
    SeedGaitAnalysis,
    analyze_seed_gait,
    report_pre_impact_state,
    report_walk,
)
from .walking.simulation import (
    SimulationOptions,
    Step,
    WalkResult,
    WalkSeries,
    WalkStatus,
    simulate,
)
from .walking.studies import (
    LedgeResult,
    TerrainStudy,
    TorqueLimitStudy,
    largest_ledge,
    terrain_study,
    torque_limit_study,
)

__all__ = [
    "BACKENDS",
    "KNEED_LEG_SCUFF_BAND",
    "REPORT_GAINS",
    "REPORT_SEED_VECTOR",
    "ROBOTS",
    "STANDARD_GRAVITY",
    "STRAIGHT_LEG_SCUFF_BAND",
    "Analysis",
    "BasinResult",
    "BatchResult",
    "BezierGait",
    "BipedError",
    "BipedParameters",
    "BipedWarning",
    "Chart",
    "ClfQp",
    "ClfQpSettings",
    "ConstraintValue",
    "ControlOutput",
    "Controller",
    "DenseCheck",
    "DenseMargin",
    "DependencyError",
    "Drive",
    "FeedbackLinearization",
    "Flat",
    "FootPoint",
    "GaitDesign",
    "GaitError",
    "GaitLibrary",
    "GaitOptimizationResult",
    "GaitProblem",
    "ImpactResult",
    "InvarianceResidual",
    "IterationReport",
    "JointLimit",
    "JointPD",
    "Ledge",
    "LedgeResult",
    "Leg",
    "LibraryEntry",
    "MismatchStudy",
    "ModelError",
    "Motor",
    "MotorSpec",
    "OutputMap",
    "ParameterError",
    "PeriodicOrbit",
    "PerturbationStudy",
    "PhasePortrait",
    "PhaseVariable",
    "PlanarBiped",
    "PoincareResult",
    "Profile",
    "QpSolution",
    "RabbitParameters",
    "ReportWalk",
    "RobotDescription",
    "RunOptions",
    "SeedGaitAnalysis",
    "SimulationOptions",
    "Slope",
    "SpeedChangeWalk",
    "StanceDynamics",
    "StateError",
    "Step",
    "Terrain",
    "TerrainStudy",
    "ThreeLinkBiped",
    "TorqueLimitStudy",
    "Trial",
    "UnlimitedJointWarning",
    "WalkCheck",
    "WalkResult",
    "WalkSeries",
    "WalkStatus",
    "ZeroDynamics",
    "__version__",
    "analyze",
    "analyze_seed_gait",
    "basin_of_attraction",
    "build_library",
    "default_gait",
    "default_gait_path",
    "default_scuff_band",
    "dense_check",
    "design_robot",
    "distribute",
    "evaluate_gait_constraints",
    "impact_invariance_residual",
    "kick_study",
    "largest_ledge",
    "library_mismatch",
    "load_gait",
    "load_library",
    "load_robot",
    "mismatch_study",
    "optimize_gait",
    "phase_portrait",
    "poincare_analysis",
    "rabbit",
    "rabbit_description",
    "rabbit_gait",
    "rabbit_urdf",
    "report_pre_impact_state",
    "report_walk",
    "return_map",
    "robot_mismatch",
    "save_gait",
    "save_library",
    "shipped_gait",
    "shipped_robot",
    "shipped_robot_files",
    "shipped_urdf_path",
    "simulate",
    "simulate_batch",
    "solve_gait",
    "speed_grid",
    "terrain_study",
    "three_link_description",
    "three_link_urdf",
    "torque_limit_study",
    "verify_walk",
    "walk_speed_schedule",
    "write_robot",
    "write_three_link_urdf",
]
