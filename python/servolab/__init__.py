"""servolab: robot joint drives as acausal Modelica models, exported as FMI 2.0 FMUs.

The package is organised by role:

* :mod:`servolab.compiler` -- Modelica (through rumoca) to FMI 2.0 FMUs: front-end
  adapter, flat model, passes, C code generation, packaging, manifest builds;
* :mod:`servolab.sim` -- the plant layer (:class:`Plant`), the co-simulation
  master (:func:`cosimulate`) and the parameter-sweep engine (:func:`sweep`,
  loaded on first use);
* :mod:`servolab.analysis` -- step metrics, linearization, sampled-loop
  prediction, frequency responses, PWM ripple;
* :mod:`servolab.control`, :mod:`servolab.sensors` -- digital controllers and
  sampled sensors; :mod:`servolab.plotting`, :mod:`servolab.errors`.

``import servolab`` loads neither sympy nor rumoca nor the compiler: the build
functions and the analysis package are imported when first used, so a process
that only co-simulates (a sweep worker) starts fast.
"""

from importlib import import_module

from .errors import (
    AnalysisError,
    ConfigurationError,
    ControllerError,
    CosimulationError,
    FMUError,
    ModelError,
    ServoLabError,
    StructureError,
    ToolchainError,
    UnsupportedError,
)
from .sim import CosimResult, Plant, cosimulate

__version__ = "0.1.0"

# name -> module that defines it, imported on first access (PEP 562)
_LAZY = {
    "build_fmu": "servolab.compiler.packaging",
    "build_all": "servolab.compiler.manifest",
    "analysis": "servolab.analysis",
    "compiler": "servolab.compiler",
    "control": "servolab.control",
    "sensors": "servolab.sensors",
    "plotting": "servolab.plotting",
    "sweep": "servolab.sim.sweep:sweep",
    "System": "servolab.sim.system:System",
    "cosimulate_system": "servolab.sim.system:cosimulate_system",
    "write_ssp": "servolab.sim.ssp:write_ssp",
    "read_ssp": "servolab.sim.ssp:read_ssp",
    "robot": "servolab.robot",
    "regression": "servolab.regression",
}

__all__ = ["__version__", "build_fmu", "build_all", "cosimulate", "CosimResult", "Plant", "sweep",
           "System", "cosimulate_system", "write_ssp", "read_ssp",
           "analysis", "compiler", "control", "sensors", "plotting", "robot", "regression",
           "ServoLabError", "ModelError", "UnsupportedError", "StructureError", "ToolchainError",
           "ConfigurationError", "CosimulationError", "ControllerError", "FMUError",
           "AnalysisError"]


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'servolab' has no attribute {name!r}")
    module, _, attr = module.partition(":")     # "module:attr" names an attribute
    value = import_module(module)
    if attr or not module.endswith("." + name):
        value = getattr(value, attr or name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
