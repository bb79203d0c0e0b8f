"""beaver_cas: flight dynamics and control of the DHC-2 Beaver on one CasADi graph."""

from importlib.metadata import version

from . import actuators, autopilot, optimize, sensors, signals
from .aircraft import Aircraft, Limits
from .batch import BatchResult, approach_batch, simulate_batch
from .blocks import Controller
from .codegen import CodegenError, CompiledModel, compiled_model, export
from .conditions import Condition, PullUp, SteadyRoll, SteadySideslip, SteadyTurn, WingsLevel
from .environment import Environment
from .errors import (
    AircraftDataError,
    AircraftMismatchError,
    BatchFileError,
    BeaverError,
    BeaverWarning,
    LinearModelFileError,
    ModelInputError,
    ParameterError,
    ParameterTypeError,
    SimulationStoppedWarning,
    TrimError,
    TrimFileError,
    ValidityWarning,
)
from .linearize import FDC_OUTPUTS, SUBSYSTEMS, jacobians, linearize, load_linear, save_linear
from .model import DOMAIN, OUTPUT_NAMES, OUTPUTS, XFIX_PRESETS, BeaverModel, default_model, domain_violation, xfix_vector
from .modes import Mode, Modes, modes
from .nav import ILS, VOR, ILSErrors, ils_noise, ils_noise_filters
from .optimize import OptimizationError, Trajectory, TrajectoryProblem
from .signals import Signal
from .simulate import SimResult, simulate
from .trim import TrimPoint, best_climb, min_power_speed, trim, trim_sweep
from .variables import INPUT_NAMES, INPUTS, STATE_NAMES, STATES, SignalInfo, Signals
from .wind import BoundaryLayerWind, ConstantWind, Dryden, Gust, Wind

__version__ = version("beaver_cas")

__all__ = [
    "AircraftMismatchError",
    "BatchResult",
    "Controller",
    "LinearModelFileError",
    "DOMAIN",
    "Environment",
    "Gust",
    "OptimizationError",
    "Trajectory",
    "TrajectoryProblem",
    "actuators",
    "approach_batch",
    "autopilot",
    "optimize",
    "domain_violation",
    "sensors",
    "CodegenError",
    "CompiledModel",
    "compiled_model",
    "export",
    "ILS",
    "ILSErrors",
    "VOR",
    "ils_noise",
    "ils_noise_filters",
    "BoundaryLayerWind",
    "ConstantWind",
    "Dryden",
    "Signal",
    "SimResult",
    "Wind",
    "signals",
    "simulate",
    "simulate_batch",
    "FDC_OUTPUTS",
    "SUBSYSTEMS",
    "Mode",
    "Modes",
    "jacobians",
    "linearize",
    "load_linear",
    "modes",
    "save_linear",
    "INPUTS",
    "INPUT_NAMES",
    "OUTPUTS",
    "OUTPUT_NAMES",
    "STATES",
    "STATE_NAMES",
    "Signals",
    "XFIX_PRESETS",
    "Aircraft",
    "AircraftDataError",
    "BatchFileError",
    "BeaverError",
    "BeaverWarning",
    "ParameterError",
    "ParameterTypeError",
    "SimulationStoppedWarning",
    "BeaverModel",
    "Condition",
    "Limits",
    "ModelInputError",
    "PullUp",
    "SignalInfo",
    "SteadyRoll",
    "SteadySideslip",
    "SteadyTurn",
    "TrimError",
    "TrimFileError",
    "TrimPoint",
    "ValidityWarning",
    "WingsLevel",
    "best_climb",
    "default_model",
    "min_power_speed",
    "trim",
    "trim_sweep",
    "xfix_vector",
]
