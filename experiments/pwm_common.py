"""Shared set-up of the PWM / H-bridge experiments (issue 4): the PWMDrive,
AveragedDrive and GateDrive FMUs, a thin FMU2Slave wrapper for explicit
Co-Simulation step loops, the analytic ripple formulas and the switching
instants of the PWM modulator.

The ripple formulas (lecture notes §2.3), with ``T = 1/f``:

* bipolar, leg duty ``d = (1 + m)/2``, armature voltage ±Vdc:
  ``Δi = 2·Vdc·d·(1 − d)/(L·f)`` (linear, T ≪ L/R);
* unipolar, sawtooth: the armature sees ±Vdc for ``|m|·T`` and 0 otherwise:
  ``Δi = Vdc·|m|·(1 − |m|)/(L·f)``; triangle: the two legs' pulses interleave,
  the armature voltage switches at ``2f``: half that (the same formula at 2f);
* the exact RL form for a square wave of height ΔV, duty δ and period T_v
  into R-L: ``Δi = (ΔV/R)(1 − e^(−δT_v/τ))(1 − e^(−(1−δ)T_v/τ))/(1 − e^(−T_v/τ))``,
  ``τ = L/R``.  In the bridge the current always flows through two on-state
  elements (switches or diodes), so R is ``R + 2·Ron``.
"""

import ctypes
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, print_table, pyplot, write_csv  # noqa: E402,F401

import servolab  # noqa: E402,F401  (common put python/ on the path if needed)

MODELS = ("PWMDrive", "AveragedDrive", "GateDrive")


def fmu_path(name, fmu=None):
    """Path of fmus/<name>.fmu (built by servolab.build.build_all if stale), or `fmu`."""
    if fmu is not None:
        return Path(fmu)
    from servolab.compiler.manifest import build_all
    for path in build_all(ROOT / "fmus" / "manifest.toml", log=lambda line: None):
        if path.name == f"{name}.fmu":
            return path
    raise FileNotFoundError(f"fmus/manifest.toml does not list {name}")


_EXTRACTED = {}


class Drive:
    """An instantiated, initialized Co-Simulation FMU with a simple stepping API.

    ``Drive(fmu, params, tolerance)`` sets `params` (parameters, inputs; Real,
    Integer or Boolean) before initialization.  ``step_to(t)`` calls
    ``fmi2DoStep`` from the current time to `t` (one step); ``get(names)``
    returns the Real values as a numpy array; ``set(name, value)`` sets an
    input.  FMU log messages are collected in ``log``.
    """

    def __init__(self, fmu, params=None, tolerance=None):
        import fmpy
        from fmpy import calloc, free
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                               fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                               fmi2CallbackLoggerTYPE)

        fmu = str(fmu)
        key = (fmu, Path(fmu).stat().st_mtime_ns)
        if key not in _EXTRACTED:
            _EXTRACTED[key] = (fmpy.read_model_description(fmu), fmpy.extract(fmu))
        self.md, unzip = _EXTRACTED[key]
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log = []
        cb = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(ctypes.byref(cb))
        except Exception:  # pragma: no cover
            pass
        self._callbacks = cb
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=self.md.modelName.split(".")[-1])
        self.slave.instantiate(callbacks=cb)
        self.slave.setupExperiment(tolerance=tolerance, startTime=0.0)
        for name, value in (params or {}).items():
            self.set(name, value)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.t = 0.0

    def _log(self, env, instance, status, category, message):
        self.log.append((int(status), message.decode("utf-8", "replace") if message else ""))

    def set(self, name, value):
        var = self.vars[name]
        if var.type == "Real":
            self.slave.setReal([var.valueReference], [float(value)])
        elif var.type in ("Integer", "Enumeration"):
            self.slave.setInteger([var.valueReference], [int(value)])
        elif var.type == "Boolean":
            self.slave.setBoolean([var.valueReference], [bool(value)])
        else:
            raise TypeError(f"{name}: unsupported type {var.type}")

    def get(self, names):
        return np.array(self.slave.getReal([self.vars[n].valueReference for n in names]))

    def step_to(self, t):
        if t > self.t:
            self.slave.doStep(self.t, t - self.t)
            self.t = t

    def sample(self, times, names):
        """Step to every time in `times` (increasing) and return (len(times), len(names))."""
        out = np.empty((len(times), len(names)))
        vrs = [self.vars[n].valueReference for n in names]
        for k, t in enumerate(times):
            self.step_to(float(t))
            out[k] = self.slave.getReal(vrs)
        return out

    def free(self):
        try:
            self.slave.terminate()
        except Exception:
            pass
        self.slave.freeInstance()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()


# ---- analytic ripple -------------------------------------------------------------

def voltage_wave(m, pwm_mode, carrier, Vdc, f):
    """(ΔV, δ, f_v): height, duty and frequency of the armature voltage square wave."""
    if pwm_mode == 1:
        return 2 * Vdc, (1 + m) / 2, f
    return Vdc, abs(m), (f if carrier == 1 else 2 * f)


def ripple_linear(m, pwm_mode, carrier, Vdc, L, f):
    """Peak-to-peak ripple of the lecture notes' linear (T ≪ L/R) formulas."""
    if pwm_mode == 1:
        d = (1 + m) / 2
        return 2 * Vdc * d * (1 - d) / (L * f)
    a = abs(m)
    di = Vdc * a * (1 - a) / (L * f)
    return di if carrier == 1 else di / 2


def ripple_exact(m, pwm_mode, carrier, Vdc, L, f, R_tot):
    """Exact steady-state peak-to-peak ripple of the square wave into R_tot-L."""
    dV, delta, fv = voltage_wave(m, pwm_mode, carrier, Vdc, f)
    if delta <= 0 or delta >= 1:
        return 0.0
    Tv, tau = 1 / fv, L / R_tot
    return (dV / R_tot) * (-math.expm1(-delta * Tv / tau)) * (-math.expm1(-(1 - delta) * Tv / tau)) \
        / (-math.expm1(-Tv / tau))


def edges(m, pwm_mode, carrier, T, t_dead=0.0):
    """Sorted gate-edge instants within one PWM period [0, T) (offsets from its start).

    Mirrors the PWM block's documented timing: leg 1 duty d1 = (1+m)/2; leg 2
    the complement (bipolar) or its own duty (1-m)/2 (unipolar); a sawtooth puts
    the high interval at the period start, a triangle centres it; the turn-on
    following each edge is delayed by t_dead.
    """
    d1 = (1 + m) / 2
    d2 = d1 if pwm_mode == 1 else (1 - m) / 2
    out = set()
    for d in (d1, d2):
        if 0 < d < 1:
            a, b = ((0.0, d * T) if carrier == 1 else ((1 - d) * T / 2, (1 + d) * T / 2))
            for e in (a, b):
                out.add(e)
                if t_dead > 0:
                    out.add(e + t_dead)
    return sorted(x for x in out if 0 <= x < T)


def period_grid(t0, T, n, extra=()):
    """n equal points per period from t0 (exclusive) to t0 + T (inclusive), plus t0 + extra."""
    pts = t0 + T * np.arange(1, n + 1) / n
    if len(extra):
        pts = np.union1d(pts, t0 + np.asarray(extra, float))
        pts = pts[pts > t0]
    return pts


def steady_periods(L, R_tot, T, tau_count=14.0, minimum=4):
    """Number of PWM periods to wait for the RL current to reach its periodic steady state."""
    return max(minimum, int(math.ceil(tau_count * L / R_tot / T)))
