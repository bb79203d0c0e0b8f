"""beaver_cas: flight dynamics and control of the DHC-2 Beaver on one CasADi graph."""

from .aircraft import Aircraft, Limits
from .errors import AircraftDataError, BeaverError, ModelInputError, ValidityWarning
from .model import OUTPUTS, XFIX_PRESETS, BeaverModel, default_model, xfix_vector
from .variables import INPUTS, STATES, SignalInfo

__version__ = "0.1.0"

__all__ = [
    "INPUTS",
    "OUTPUTS",
    "STATES",
    "XFIX_PRESETS",
    "Aircraft",
    "AircraftDataError",
    "BeaverError",
    "BeaverModel",
    "Limits",
    "ModelInputError",
    "SignalInfo",
    "ValidityWarning",
    "default_model",
    "xfix_vector",
]
