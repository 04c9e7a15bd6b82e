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
