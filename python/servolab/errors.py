"""Exceptions raised by servolab.

Every error a user can cause carries a short message naming the file and line,
the variables or the parameter involved, so the command line can print it
without a traceback.
"""

__all__ = [
    "ServoLabError",
    "ModelError",
    "UnsupportedError",
    "StructureError",
    "ToolchainError",
    "ConfigurationError",
    "CosimulationError",
    "ControllerError",
    "FMUError",
    "AnalysisError",
]


class ServoLabError(Exception):
    """Base class of all servolab errors."""


class ModelError(ServoLabError, ValueError):
    """The Modelica source is wrong: syntax error, unknown class, unbalanced model.

    Parameters
    ----------
    message : str
        What is wrong.
    location : SourceLocation or str, optional
        Where (``file:line``); prefixed to the message.
    """

    def __init__(self, message, location=None):
        self.location = location
        super().__init__(f"{location}: {message}" if location else message)


class UnsupportedError(ModelError, NotImplementedError):
    """The model uses a construct outside the subset servolab compiles."""


class StructureError(ModelError):
    """The equations cannot be brought into a causal form (singular, ill-posed)."""


class ToolchainError(ServoLabError, RuntimeError):
    """The C compiler is missing or failed."""


class ConfigurationError(ServoLabError, ValueError):
    """An argument of a co-simulation, a sensor or a build is invalid (found before the run starts).

    Examples: a delay outside ``[0, sample_period]``, an unknown start-value
    name, a sensor on a variable the FMU does not have, a non-positive
    sample period, a run that would exceed the trace-size limit, an encoder
    with ``cpr = 0``, a build output directory that is a file.

    Parameters
    ----------
    message : str
        What is wrong.
    name : str, optional
        The argument or variable involved (also in the message).
    """

    def __init__(self, message, name=None):
        self.name = name
        super().__init__(message)


class CosimulationError(ServoLabError, RuntimeError):
    """A co-simulation failed while running.

    Parameters
    ----------
    message : str
        What went wrong; the message names the time and the variable,
        function or controller involved.
    time : float, optional
        Simulation time [s] at which it went wrong.
    name : str, optional
        The input, FMI function or controller involved.
    """

    def __init__(self, message, time=None, name=None):
        self.time = time
        self.name = name
        super().__init__(message)


class ControllerError(CosimulationError):
    """The controller raised, or returned a command that cannot be applied
    (an unknown input name, a non-numeric or non-finite value).

    The exception the controller raised, if any, is chained as ``__cause__``.
    """


class FMUError(CosimulationError):
    """An FMI call of the plant FMU failed (status error, fatal or discard).

    Attributes
    ----------
    function : str
        The FMI function that failed (``fmi2DoStep``, ...); also ``name``.
    status : int
        Its FMI status.
    log : list of str
        The messages the FMU sent to the logger callback, oldest first (the
        message includes them).
    """

    def __init__(self, message, time=None, function=None, status=None, log=()):
        self.function = function
        self.status = status
        self.log = list(log)
        super().__init__(message, time=time, name=function)


class AnalysisError(ServoLabError, ValueError):
    """Bad arguments to an analysis function, or an FMU that cannot be linearized."""
