"""Compiled exact reference of the switch-level PWMDrive circuit (issue 11), in C.

``pwm_reference.c`` next to this file is the circuit written by hand in plain C, the method of
``tests/library/pwm_reference.py`` (the pure-numpy reference the tests use): per switch/diode
mode the bridge's Thevenin form ``v_arm = V_th - R_th*i`` and the diode thresholds
``s_k = s0_k + s1_k*i``; the motor ``x' = A x + f`` in ``x = (i, w_m)`` in closed form with its
two real eigenvalues, ``phi_m`` its exact integral; gate edges at their exact instants, diode
switchings at Newton roots of ``i(t) = threshold`` on the exact solution, Modelica's event
iteration for the diode states.  The data of each of the 256 modes (4 gate bits, 4 diode bits) is
computed once, on first use, and cached: the physical floor an implementation of this circuit
runs near.  It is compiled on first use with the C compiler servolab builds FMUs with (``CC``,
else ``cc`` or ``gcc``) into a temporary directory and called through ctypes.

    python benchmarks/pwm_reference.py [--stop 1.0] [--m 0.5] [--repeat 3]

prints the wall time of ``stop`` seconds at constant ``m`` (best of ``repeat``) and the
real-time factor.  ``benchmarks/pwm_speed.py`` uses :func:`simulate` and :class:`Reference`.
"""

import argparse
import ctypes
import math
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).with_name("pwm_reference.c")
PARAMETERS = dict(Vdc=12.0, f_pwm=20e3, pwm_mode=1, carrier=1, t_dead=0.0, Ron=1e-3, Goff=1e-6, Vknee=0.0,
                  R=1.9, L=65e-6, Kt=13.4e-3, Im=5.8e-7, r=66.0, Il=2e-3, b=1e-2, tau_ext=0.0)
FAILURES = {1: "complex or repeated eigenvalues of the motor are not supported",
            2: "too many diode events between two gate edges (chattering)"}
_library = None


def _compile():
    """The reference as a loaded shared library (compiled once per process)."""
    global _library
    if _library is None:
        cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
        if not cc:
            raise RuntimeError("no C compiler found for benchmarks/pwm_reference.c (set CC)")
        out = Path(tempfile.mkdtemp(prefix="pwm_reference_")) / "pwm_reference.so"
        subprocess.run([cc, "-O2", "-std=c99", "-shared", "-fPIC", str(SOURCE), "-o", str(out), "-lm"],
                       check=True)
        lib = ctypes.CDLL(str(out))
        lib.pf_size.restype = ctypes.c_long
        lib.pf_init.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        lib.pf_advance_to.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double]
        lib.pf_advance_to.restype = ctypes.c_double
        lib.pf_failed.argtypes = [ctypes.c_void_p]
        lib.pf_states.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        _library = lib
    return _library


def parameter_vector(p):
    """The parameters as the flat array the C code reads (index = position)."""
    J = p["Im"] + p["Il"] / p["r"] ** 2
    keys = ("Vdc", "f_pwm", "pwm_mode", "carrier", "t_dead", "Ron", "Goff", "Vknee", "R", "L", "Kt", "Im", "r",
            "Il", "b", "tau_ext")
    derived = [J, p["b"] / p["r"] ** 2, p["tau_ext"] / (p["r"] * J), 1.0 / p["f_pwm"]]
    return np.array([float(p[k]) for k in keys] + derived)


class Reference:
    """The circuit from rest at t = 0, advanced by :meth:`advance_to` (one C call each).

    Parameters
    ----------
    **parameters
        PWMDrive parameters (``Vdc, f_pwm, pwm_mode, carrier, t_dead, Ron, Goff, Vknee, R, L,
        Kt, Im, r, Il, b``) and the constant ``tau_ext``; the Modelica defaults otherwise.
    """

    def __init__(self, **parameters):
        unknown = set(parameters) - set(PARAMETERS)
        if unknown:
            raise TypeError(f"unknown parameters {sorted(unknown)}")
        p = {**PARAMETERS, **parameters}
        self.gear = float(p["r"])
        self._lib = _compile()
        self._state = ctypes.create_string_buffer(self._lib.pf_size())
        c = parameter_vector(p)          # alive through the call that copies it
        self._lib.pf_init(self._state, c.ctypes.data)
        self._x = np.zeros(3)

    def advance_to(self, t, m):
        """Run to time `t` with the signed duty `m` sampled at every period start on the way.

        Parameters
        ----------
        t : float
            End time [s].
        m : float
            Signed duty (clamped to [-1, 1] as PWM.mo does).

        Returns
        -------
        float
            The motor speed w_m at `t` [rad/s].
        """
        w_m = self._lib.pf_advance_to(self._state, t, m)
        if w_m != w_m:
            raise RuntimeError(FAILURES.get(self._lib.pf_failed(self._state), "the state is not finite"))
        return w_m

    def states(self):
        """(i, w_m, phi_m) now.

        Returns
        -------
        tuple of float
            Armature current [A], motor speed [rad/s] and angle [rad].
        """
        self._lib.pf_states(self._state, self._x.ctypes.data)
        return float(self._x[0]), float(self._x[1]), float(self._x[2])


def simulate(stop, m, **parameters):
    """(i, w_m, phi_m) of PWMDrive at `stop` from rest at constant duty `m`, exactly.

    Parameters
    ----------
    stop : float
        End time [s].
    m : float
        Signed duty (clamped to [-1, 1] as PWM.mo does).
    **parameters
        As :class:`Reference`.

    Returns
    -------
    tuple of float
        (i, w_m, phi_m).
    """
    reference = Reference(**parameters)
    reference.advance_to(float(stop), m)
    return reference.states()


def main(argv=None):
    """Print the wall time and real-time factor of the compiled reference.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--m", type=float, default=0.5, help="constant duty")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args(argv)
    best, x = math.inf, None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        x = simulate(args.stop, args.m)
        best = min(best, time.perf_counter() - t0)
    print(f"compiled exact reference (C), PWMDrive defaults, m = {args.m}, {args.stop:g} s: "
          f"{best * 1e3:.1f} ms (best of {args.repeat}), {args.stop / best:.0f}x real time")
    print(f"  final i = {x[0]:.12g} A, w_m = {x[1]:.12g} rad/s, phi_m = {x[2]:.12g} rad")


if __name__ == "__main__":
    main()
