"""servolab: robot joint drives as acausal Modelica models, exported as FMI 2.0 FMUs."""

__version__ = "0.1.0"

from .errors import ModelError, ServoLabError, StructureError, ToolchainError, UnsupportedError  # noqa: E402
from .fmu import build_fmu  # noqa: E402

__all__ = ["__version__", "build_fmu", "ServoLabError", "ModelError", "UnsupportedError",
           "StructureError", "ToolchainError"]
