"""lmi_gimc — robust GIMC controller design by convex optimisation.

The public API, as a table of contents:

Systems and norms
    hinf_norm, frequency_response, lft, partition, is_stable
Generalized plants and assumptions
    mixed_sensitivity_plant, gimc_plant, left_coprime (the residual of GIMC), check_assumptions
Synthesis (one result type for every method)
    hinfsyn(P, nmeas, ncon, method="lmi" | "riccati" | "youla"), h2syn, h2_norm, Design
Youla bases and specifications
    Laguerre, Kautz, OrthonormalBasis, FIR, DiscreteLaguerre,
    StepEnvelope, PeakControl, DCGain, IntegralAction, HighFrequencyGain,
    HinfBound
Compare and sweep
    compare, compare_table, rows_to_markdown, run_sweep, parse_param_spec
Problems and GIMC
    load_problem, problem_from_dict, Problem, design_problem, design_gimc, GimcDesign,
    MixedSensitivityDesign, GimcLoop, robust_stability
Controller files and sampled implementations
    save_controller, load_controller, export_design, discrete_implementation
Errors
    LmiGimcError, ProblemError, AssumptionError, SolverError, InfeasibleError, ...
Multiobjective synthesis
    multiobjective(P, nmeas, ncon, minimize=Hinf(...) | H2(...), constraints=[...],
    region=Region(...)), MultiobjectiveDesign
"""

from __future__ import annotations

from .assumptions import Assumption, check_assumptions, failed_assumptions
from .bases import FIR, DiscreteLaguerre, Kautz, Laguerre, OrthonormalBasis
from .compare import CompareRow, compare, compare_table, rows_to_markdown
from .coprime import CoprimeFactors, left_coprime
from .errors import (
    AssumptionError,
    ImproperSystemError,
    InfeasibleError,
    LinearSystemError,
    LmiGimcError,
    OptionError,
    ProblemError,
    SolverError,
    VerificationError,
)
from .export import discrete_implementation, export_design, load_controller, save_controller
from .formulation import (
    controller_from_q,
    gimc_plant,
    mixed_sensitivity_plant,
    q_from_controller,
)
from .gimc import GimcLoop, robust_stability
from .gimc_design import GimcDesign, design_gimc, problem_plant
from .gimc_robust import RobustSpec
from .norms import hinf_norm
from .pipeline import MixedSensitivityDesign, design_problem
from .problem import Problem, load_problem, problem_from_dict
from .sweep import parse_param_spec, run_sweep
from .synthesis import (
    BoundedRealCertificate,
    Certificate,
    CertificateCheck,
    Design,
    SolveStats,
    hinfsyn,
    verify_controller,
)
from .synthesis.h2 import h2_norm, h2syn
from .synthesis.multiobjective import (
    H2,
    FixedGain,
    Hinf,
    MultiobjectiveDesign,
    Region,
    channel_fixed_gain,
    multiobjective,
)
from .synthesis.youla import (
    DCGain,
    HighFrequencyGain,
    HinfBound,
    IntegralAction,
    PeakControl,
    StepEnvelope,
)
from .systems import frequency_response, is_stable, lft, partition

__version__ = "0.1.0"

__all__ = [
    # systems and norms
    "hinf_norm",
    "frequency_response",
    "lft",
    "partition",
    "is_stable",
    # generalized plants
    "mixed_sensitivity_plant",
    "gimc_plant",
    "q_from_controller",
    "controller_from_q",
    "left_coprime",
    "CoprimeFactors",
    "check_assumptions",
    "failed_assumptions",
    "Assumption",
    # synthesis
    "hinfsyn",
    "h2syn",
    "h2_norm",
    "Design",
    "SolveStats",
    "BoundedRealCertificate",
    "Certificate",
    "CertificateCheck",
    "verify_controller",
    # Youla bases and convex specifications
    "Laguerre",
    "Kautz",
    "OrthonormalBasis",
    "FIR",
    "DiscreteLaguerre",
    "StepEnvelope",
    "PeakControl",
    "DCGain",
    "IntegralAction",
    "HighFrequencyGain",
    "HinfBound",
    # problems and GIMC
    "load_problem",
    "problem_from_dict",
    "Problem",
    "problem_plant",
    "design_problem",
    "design_gimc",
    "GimcDesign",
    "MixedSensitivityDesign",
    "GimcLoop",
    "robust_stability",
    # controller files and sampled implementations
    "save_controller",
    "load_controller",
    "export_design",
    "discrete_implementation",
    # compare and sweep
    "compare",
    "compare_table",
    "rows_to_markdown",
    "CompareRow",
    "run_sweep",
    "parse_param_spec",
    # errors
    "LmiGimcError",
    "ProblemError",
    "LinearSystemError",
    "ImproperSystemError",
    "AssumptionError",
    "SolverError",
    "InfeasibleError",
    "VerificationError",
    "OptionError",
    # multiobjective synthesis (H∞/H2 channels, pole regions)
    "multiobjective",
    "Hinf",
    "H2",
    "Region",
    "MultiobjectiveDesign",
    "channel_fixed_gain",
    "FixedGain",
    "RobustSpec",
]
