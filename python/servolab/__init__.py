"""servolab: robot joint drives as acausal Modelica models, exported as FMI 2.0 FMUs."""

__version__ = "0.1.0"

from .errors import (ConfigurationError, ControllerError, CosimulationError, FMUError,  # noqa: E402
                     ModelError, ServoLabError, StructureError, ToolchainError, UnsupportedError)
from .fmu import build_fmu  # noqa: E402
from .cosim import CosimResult, cosimulate  # noqa: E402
from . import control, sensors  # noqa: E402
from . import analysis  # noqa: E402

__all__ = ["__version__", "build_fmu", "cosimulate", "CosimResult", "control", "sensors",
           "ServoLabError", "ModelError", "UnsupportedError", "StructureError", "ToolchainError",
           "ConfigurationError", "CosimulationError", "ControllerError", "FMUError"]
