"""Exception and warning types of beaver_cas.

Every error raised for bad input is a ``ValueError`` subclass whose message names the
parameter, the value received and the valid range.
"""

from __future__ import annotations


class BeaverError(Exception):
    """Base class of every beaver_cas error."""


class AircraftDataError(BeaverError, ValueError):
    """An aircraft data file or `Aircraft` field is missing, non-numeric or non-physical."""


class ModelInputError(BeaverError, ValueError):
    """A state or input passed to the model is non-finite or outside the model's domain.

    Attributes
    ----------
    signal : str
        Name of the offending state or input (e.g. ``'V'``).
    value : float
        The value received.
    """

    def __init__(self, signal: str, value: float, valid: str) -> None:
        self.signal = signal
        self.value = value
        super().__init__(f"{signal} = {value!r} is invalid: {valid}")


class ValidityWarning(UserWarning):
    """The model is evaluated outside the range its data are valid for (35–55 m/s TAS)."""
