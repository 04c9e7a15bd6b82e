"""Analysis of sampled-data servo loops: step metrics, linearization of an FMU,
exact discrete-time prediction with computation delay, frequency responses.

Conventions
-----------
A digital controller samples the plant at ``t_k = k*Ts``, computes ``u[k]`` and
applies it at ``t_k + delay`` (zero-order hold until the next command takes
effect), which are the timing semantics of :func:`servolab.cosimulate`.  The
measurement ``y[k] = y(t_k)`` is taken *before* ``u[k]`` takes effect.

* :func:`discretize` turns a continuous plant ``dx/dt = A x + B u, y = C x + D u``
  into the exact discrete model from ``u[k]`` to ``y[k]`` for any delay
  ``d = m*Ts + delta`` (``0 <= delta < Ts``).  Within one period the input is
  ``u[k-m-1]`` during the first ``delta`` and ``u[k-m]`` for the rest, hence::

      x[k+1] = Phi x[k] + Gamma1 u[k-m-1] + Gamma0 u[k-m]
      Phi    = e^{A Ts}
      Gamma0 = int_0^{Ts-delta} e^{A s} ds B
      Gamma1 = e^{A (Ts-delta)} int_0^{delta} e^{A s} ds B

  (``delta = 0``: the ZOH model; ``d = Ts``: the ZOH model times ``z^-1``).  The
  past inputs become states; the result is a plain ``control.StateSpace`` with
  ``dt = Ts`` and no direct feedthrough.
* A controller is given to the prediction functions as its discrete transfer
  function (``controller.transfer_function(kind="both")``, see
  :func:`controller_state_space`).  It is brought into one minimal two-input
  state space ``u = K_r(z) r + K_y(z) y`` (reference and measurement); the loop
  gain broken at the plant input is ``L(z) = -K_y(z) P(z)`` and the closed loop
  ``T(z) = K_r P / (1 + L)``.
* :func:`step_metrics` uses the definitions of ``control.step_info`` (first
  sample at or beyond the rise limits, settling = first sample after the last
  one outside the band), so both agree on the same data.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.linalg import expm

from .errors import ServoLabError

__all__ = [
    "AnalysisError",
    "StepMetrics",
    "step_metrics",
    "linearize",
    "discretize",
    "controller_parts",
    "controller_state_space",
    "LoopPrediction",
    "predict_loop",
    "predict_step",
    "evaluate_frequency_response",
    "sine_fit",
    "FrequencyResponse",
    "measure_frequency_response",
]


class AnalysisError(ServoLabError, ValueError):
    """Bad arguments to an analysis function, or an FMU that cannot be linearized."""


# --------------------------------------------------------------------------------------
# step metrics
# --------------------------------------------------------------------------------------

@dataclass
class StepMetrics:
    """Step-response characteristics (times in s, overshoot/undershoot in %).

    ``rise_time``: time from the first sample at or beyond ``rise_limits[0]`` of
    the final value to the first at or beyond ``rise_limits[1]``;
    ``settling_time``: time of the first sample after the last one outside
    ``settling_threshold`` (relative to the final value) -- NaN if the last
    sample is outside; ``overshoot``: peak above the final value in % of it;
    ``steady_state_error``: ``reference - final_value`` (NaN without a
    reference).  Everything is measured from ``initial_value``.
    """

    rise_time: float
    settling_time: float
    overshoot: float
    undershoot: float
    peak: float
    peak_time: float
    settling_min: float
    settling_max: float
    final_value: float
    steady_state_error: float

    def as_dict(self):
        return asdict(self)


def step_metrics(t, y, reference=None, *, initial_value=0.0, final_value=None,
                 settling_threshold=0.02, rise_limits=(0.1, 0.9)):
    """Rise time, overshoot, settling time and steady-state error of a step response.

    Parameters
    ----------
    t, y : array_like
        Times and response (same length).
    reference : float, optional
        The commanded final value; gives ``steady_state_error = reference - final_value``.
    initial_value : float
        Value before the step; all characteristics are of ``y - initial_value``.
    final_value : float, optional
        Steady-state value; default the last sample of `y`.
    settling_threshold : float
        Relative band for the settling time (``control.step_info``'s
        ``SettlingTimeThreshold``, default 0.02).
    rise_limits : (float, float)
        Fractions of the final value for the rise time (``RiseTimeLimits``).

    Returns
    -------
    StepMetrics
        Consistent with ``control.step_info(y - initial_value, t,
        yfinal=final_value - initial_value)``.  If the response never reaches
        a rise limit, that time is NaN.
    """
    t = np.asarray(t, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if t.shape != y.shape or t.size == 0:
        raise AnalysisError(f"step_metrics: t and y must have the same non-zero length "
                            f"(got {t.size} and {y.size})")
    y0 = float(initial_value)
    z = y - y0
    yf = float(y[-1] if final_value is None else final_value)
    zf = yf - y0
    sse = float(reference) - yf if reference is not None else math.nan
    nan = math.nan
    if not np.isfinite(zf) or zf == 0.0 or not np.all(np.isfinite(z)):
        return StepMetrics(nan, nan, nan, nan, nan, nan, nan, nan, yf, sse)
    sgn = math.copysign(1.0, zf)
    lo = np.nonzero(sgn * (z - rise_limits[0] * zf) >= 0)[0]
    hi = np.nonzero(sgn * (z - rise_limits[1] * zf) >= 0)[0]
    rise = float(t[hi[0]] - t[lo[0]]) if lo.size and hi.size else nan
    outside = np.nonzero(np.abs(z / zf - 1.0) >= settling_threshold)[0]
    settled = 0 if outside.size == 0 else outside[-1] + 1
    settling = float(t[settled]) if settled < t.size else nan
    i_hi = hi[0] if hi.size else 0
    smin = min(float(z[i_hi:].min()), zf) + y0
    smax = max(float(z[i_hi:].max()), zf) + y0
    dy_os = abs((sgn * z).max()) - abs(zf)
    overshoot = abs(100.0 * dy_os / zf) if dy_os > 0 else 0.0
    y_us = z[(sgn * z).argmin()]
    undershoot = -100.0 * y_us / zf if sgn * y_us < 0 else 0.0
    ipk = int(np.abs(z).argmax())
    return StepMetrics(rise_time=rise, settling_time=settling, overshoot=float(overshoot),
                       undershoot=float(undershoot), peak=float(abs(z[ipk])) + 0.0,
                       peak_time=float(t[ipk]), settling_min=smin, settling_max=smax,
                       final_value=yf, steady_state_error=sse)


# --------------------------------------------------------------------------------------
# linearization of an FMU (Model Exchange)
# --------------------------------------------------------------------------------------

def linearize(fmu, inputs, outputs, operating_point=None, *, start_values=None, time=0.0,
              method="auto", rel_step=1e-6):
    """Linear state-space model of an FMU around an operating point.

    Uses the Model Exchange interface through fmpy's ``FMU2Model``: the states
    and their order are those of the FMU's ``ModelStructure/Derivatives``.
    With ``providesDirectionalDerivative`` the Jacobians come from
    ``fmi2GetDirectionalDerivative``; otherwise (or with ``method="central"``)
    from central differences of ``fmi2GetDerivatives`` and the outputs, with a
    perturbation ``rel_step * max(|v|, nominal)`` per state / input.

    Parameters
    ----------
    fmu : str or pathlib.Path
        FMU with Model Exchange.
    inputs, outputs : sequence of str
        Names of input variables (the B, D columns) and of variables to
        observe (the C, D rows; any Real variable, usually outputs).
    operating_point : dict, optional
        ``{name: value}``: state variables (e.g. ``"load.w"``) and inputs give
        the linearization point; other names (parameters, start values) are
        set before initialization.  Default: the FMU's initial state.
    start_values : dict, optional
        More parameters / start values set before initialization.
    time : float
        Time of the operating point.
    method : {"auto", "directional", "central"}
    rel_step : float
        Relative perturbation for central differences.

    Returns
    -------
    control.StateSpace
        Continuous, with input, output and state names.
    """
    import control
    import fmpy
    from ctypes import POINTER
    from fmpy.fmi2 import FMU2Model, fmi2Real

    inputs, outputs = list(inputs), list(outputs)
    if method not in ("auto", "directional", "central"):
        raise AnalysisError(f"linearize: unknown method {method!r}")
    md = fmpy.read_model_description(str(fmu))
    if md.modelExchange is None:
        raise AnalysisError(f"linearize: {fmu} has no Model Exchange interface")
    variables = {v.name: v for v in md.modelVariables}
    states = [d.variable.derivative for d in md.derivatives]
    state_names = [s.name for s in states]
    for name in inputs + outputs:
        if name not in variables:
            raise AnalysisError(f"linearize: unknown variable {name!r} in {fmu}")
        if variables[name].type != "Real":
            raise AnalysisError(f"linearize: {name!r} is not a Real variable")
    for name in inputs:
        if variables[name].causality != "input":
            raise AnalysisError(f"linearize: {name!r} is not an input of {fmu}")
    op = dict(operating_point or {})
    before = dict(start_values or {})
    at_state, at_input = {}, {}
    for name, value in op.items():
        if name not in variables:
            raise AnalysisError(f"linearize: unknown operating-point variable {name!r}")
        if name in state_names:
            at_state[name] = float(value)
        elif variables[name].causality == "input":
            at_input[name] = float(value)
        else:
            before[name] = value
    for name in before:
        if name not in variables:
            raise AnalysisError(f"linearize: unknown start value {name!r}")

    use_dd = method == "directional" or (
        method == "auto" and md.modelExchange.providesDirectionalDerivative)
    if use_dd and not md.modelExchange.providesDirectionalDerivative:
        raise AnalysisError(f"linearize: {fmu} does not provide directional derivatives")

    nx, nu, ny = len(states), len(inputs), len(outputs)
    unzip = fmpy.extract(str(fmu))
    model = None
    try:
        model = FMU2Model(guid=md.guid, unzipDirectory=unzip,
                          modelIdentifier=md.modelExchange.modelIdentifier,
                          instanceName="servolab_linearize")
        model.instantiate()
        model.setupExperiment(startTime=time)
        for name, value in before.items():
            _set_value(model, variables[name], value)
        for name, value in at_input.items():
            model.setReal([variables[name].valueReference], [value])
        model.enterInitializationMode()
        model.exitInitializationMode()
        for _ in range(100):       # event iteration at initialization
            if not model.newDiscreteStates()[0]:
                break
        model.enterContinuousTimeMode()
        model.setTime(time)

        x = np.zeros(nx)
        dx = np.zeros(nx)
        xp = x.ctypes.data_as(POINTER(fmi2Real))
        dxp = dx.ctypes.data_as(POINTER(fmi2Real))
        if nx:
            model.getContinuousStates(xp, nx)
        for k, name in enumerate(state_names):
            if name in at_state:
                x[k] = at_state[name]
        x0 = x.copy()
        nominal = np.ones(nx)
        if nx:
            model.getNominalsOfContinuousStates(nominal.ctypes.data_as(POINTER(fmi2Real)), nx)
        u_vr = [variables[n].valueReference for n in inputs]
        y_vr = [variables[n].valueReference for n in outputs]
        u0 = np.array(model.getReal(u_vr), dtype=float) if nu else np.zeros(0)

        def evaluate(xv, uv):
            x[:] = xv
            if nx:
                model.setContinuousStates(xp, nx)
            if nu:
                model.setReal(u_vr, list(uv))
            if nx:
                model.getDerivatives(dxp, nx)
            yv = np.array(model.getReal(y_vr), dtype=float) if ny else np.zeros(0)
            return dx.copy(), yv

        A = np.zeros((nx, nx))
        B = np.zeros((nx, nu))
        C = np.zeros((ny, nx))
        D = np.zeros((ny, nu))
        if use_dd:
            evaluate(x0, u0)
            x_vr = [s.valueReference for s in states]
            dx_vr = [d.variable.valueReference for d in md.derivatives]
            unknown = dx_vr + y_vr
            known = x_vr + u_vr
            for j in range(nx + nu):
                col = np.array(model.getDirectionalDerivative(unknown, [known[j]], [1.0]))
                if j < nx:
                    A[:, j], C[:, j] = col[:nx], col[nx:]
                else:
                    B[:, j - nx], D[:, j - nx] = col[:nx], col[nx:]
        else:
            u_nom = np.array([abs(variables[n].nominal or 1.0) for n in inputs])
            for j in range(nx):
                h = rel_step * max(abs(x0[j]), abs(nominal[j]), 1e-300)
                e = np.zeros(nx)
                e[j] = h
                fp, yp = evaluate(x0 + e, u0)
                fm, ym = evaluate(x0 - e, u0)
                A[:, j] = (fp - fm) / (2 * h)
                C[:, j] = (yp - ym) / (2 * h)
            for j in range(nu):
                h = rel_step * max(abs(u0[j]), u_nom[j])
                e = np.zeros(nu)
                e[j] = h
                fp, yp = evaluate(x0, u0 + e)
                fm, ym = evaluate(x0, u0 - e)
                B[:, j] = (fp - fm) / (2 * h)
                D[:, j] = (yp - ym) / (2 * h)
            evaluate(x0, u0)
        model.terminate()
    except ServoLabError:
        raise
    except Exception as exc:  # fmpy raises plain Exceptions on FMU errors
        raise AnalysisError(f"linearize: the FMU {fmu} failed: {exc}") from exc
    finally:
        if model is not None:
            try:
                model.freeInstance()
            except Exception:
                pass
        shutil.rmtree(unzip, ignore_errors=True)
    return control.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=state_names)


def _set_value(model, var, value):
    vr = [var.valueReference]
    if var.type == "Real":
        model.setReal(vr, [float(value)])
    elif var.type in ("Integer", "Enumeration"):
        model.setInteger(vr, [int(value)])
    elif var.type == "Boolean":
        model.setBoolean(vr, [bool(value)])
    else:
        model.setString(vr, [str(value)])


# --------------------------------------------------------------------------------------
# exact discretization with computation delay
# --------------------------------------------------------------------------------------

def _zoh_integrals(A, B, tau):
    """(e^{A tau}, int_0^tau e^{A s} ds B) from one matrix exponential."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * tau)
    return E[:n, :n], E[:n, n:]


def _split_delay(sample_period, delay):
    """delay = m*Ts + delta with 0 <= delta < Ts (snapped to 0 within 1e-9*Ts)."""
    Ts = float(sample_period)
    if not (Ts > 0 and np.isfinite(Ts)):
        raise AnalysisError(f"sample period must be positive, got {sample_period!r}")
    d = float(delay)
    if not (d >= 0 and np.isfinite(d)):
        raise AnalysisError(f"delay must be >= 0, got {delay!r}")
    m = int(math.floor(d / Ts))
    delta = d - m * Ts
    tol = 1e-9 * Ts
    if delta < tol:
        delta = 0.0
    elif Ts - delta < tol:
        m, delta = m + 1, 0.0
    return m, delta


def discretize(plant, sample_period, delay=0.0):
    """Exact discrete model of a continuous plant under ZOH with computation delay.

    Parameters
    ----------
    plant : control.StateSpace or control.TransferFunction
        Continuous-time plant (e.g. from :func:`linearize`).
    sample_period : float
        Ts [s].
    delay : float
        Computation delay d >= 0: ``u[k]`` is applied at ``t_k + d``.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = Ts``) model from ``u[k]`` to ``y[k] = y(t_k)`` (taken
        before ``u[k]`` acts), states ``[x, u[k-m-1] (if delta>0 or D!=0),
        u[k-m], ..., u[k-1]]``, no direct feedthrough.  Exact (up to the matrix
        exponential) for any d, integer multiple of Ts or not.
    """
    import control

    sys = plant if isinstance(plant, control.StateSpace) else control.ss(plant)
    if not sys.isctime(strict=True):
        raise AnalysisError("discretize: the plant must be a continuous-time system")
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (sys.A, sys.B, sys.C, sys.D))
    n, nu = B.shape
    ny = C.shape[0]
    Ts = float(sample_period)
    m, delta = _split_delay(Ts, delay)

    Phi, Gam = _zoh_integrals(A, B, Ts)
    states = list(sys.state_labels)
    if delta == 0.0 and not np.any(D):
        Ad, Bd, Cd = Phi, Gam, C
    else:
        # z = [x; v[k-1]]  with v the (m-sample delayed) input
        Phi_r, Gam0 = _zoh_integrals(A, B, Ts - delta)
        _, Gam_d = _zoh_integrals(A, B, delta)
        Gam1 = Phi_r @ Gam_d
        Ad = np.block([[Phi, Gam1], [np.zeros((nu, n)), np.zeros((nu, nu))]])
        Bd = np.vstack([Gam0, np.eye(nu)])
        Cd = np.hstack([C, D])
        states += [f"{u}[k-{m + 1}]" for u in sys.input_labels]
    # m whole samples of delay: a shift register in front of the core
    for j in range(m):
        nz = Ad.shape[0]
        # new input register r[k] = u[k-1-j'] chain: core input is the register output
        Ad = np.block([[Ad, Bd], [np.zeros((nu, nz)), np.zeros((nu, nu))]])
        Bd = np.vstack([np.zeros((nz, nu)), np.eye(nu)])
        Cd = np.hstack([Cd, np.zeros((ny, nu))])
        states += [f"{u}[k-{m - j}]" for u in sys.input_labels]
    return control.ss(Ad, Bd, Cd, np.zeros((ny, nu)), Ts,
                      inputs=list(sys.input_labels), outputs=list(sys.output_labels),
                      states=states)


# --------------------------------------------------------------------------------------
# loop prediction
# --------------------------------------------------------------------------------------

def _controller_object(controller):
    import control

    obj = controller
    if hasattr(obj, "transfer_function") and not isinstance(obj, control.LTI):
        try:        # servolab.control.PID: the 1x2 system [C_r, -C_y] from (r, y)
            obj = obj.transfer_function(kind="both")
        except TypeError:
            obj = obj.transfer_function()
    return obj


def controller_state_space(controller, sample_period=None):
    """The controller as one minimal discrete state space from ``(r, y)`` to ``u``.

    `controller` is an object with ``transfer_function()`` (servolab.control
    controllers: ``transfer_function(kind="both")`` is used when accepted, so
    derivative on measurement is honoured), a discrete ``control`` LTI
    system, or a pair ``(K_r, K_y)`` meaning ``u = K_r r + K_y y``.  A SISO
    system ``K`` is error feedback ``u = K (r - y)``, i.e. ``(K, -K)``; a
    system with two inputs is read as inputs ``(r, y)``.

    Transfer functions are put over a common denominator (the larger one when
    it contains the other) and realized in observable canonical form; the
    result is then reduced to its controllable and observable part, so a pole
    shared by both channels (a PID's integrator) appears once in the loop --
    a non-minimal realization would leave an uncancelled closed-loop pole at
    ``z = 1``.
    """
    import control

    obj = _controller_object(controller)
    if isinstance(obj, (tuple, list)) and len(obj) == 2:
        if not all(isinstance(k, control.LTI) for k in obj):
            raise AnalysisError("controller_state_space: a pair must hold two LTI systems")
        K = _common_denominator_ss(obj[0], obj[1])
    elif isinstance(obj, control.LTI):
        if obj.noutputs != 1 or obj.ninputs not in (1, 2):
            raise AnalysisError(f"controller_state_space: expected 1 or 2 inputs and 1 output, "
                                f"got {obj.ninputs} inputs and {obj.noutputs} outputs")
        if obj.ninputs == 1:
            K = _common_denominator_ss(obj, -obj)
        elif isinstance(obj, control.StateSpace):
            K = obj
        else:     # MIMO tf -> ss needs slycot: column by column
            K = _common_denominator_ss(obj[0, 0], obj[0, 1])
    else:
        raise AnalysisError(f"controller_state_space: cannot read a transfer function from "
                            f"{controller!r}")
    if K.isctime(strict=True):
        raise AnalysisError("controller_state_space: the controller must be discrete-time")
    if sample_period is not None and K.dt not in (True, None) and \
            not math.isclose(float(K.dt), float(sample_period), rel_tol=1e-9):
        raise AnalysisError(f"controller_state_space: controller sample period {K.dt} differs "
                            f"from the plant's {sample_period}")
    dt = K.dt if sample_period is None or K.dt not in (True, None) else float(sample_period)
    A, B, C, D = _minimal(*_mats(K))
    return control.ss(A, B, C, D, dt, inputs=["r", "y"], outputs=["u"])


def controller_parts(controller, sample_period=None):
    """(K_r, K_y): the two channels of ``u = K_r(z) r + K_y(z) y`` (state spaces
    sharing the states of :func:`controller_state_space`)."""
    K = controller_state_space(controller, sample_period)
    return K[0, 0], K[0, 1]


def _tf_coeffs(sys):
    import control
    tf = control.tf(sys)
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    num = np.trim_zeros(num, "f") if np.any(num) else np.zeros(1)
    den = np.trim_zeros(den, "f")
    return num / den[0], den / den[0]


def _divides(big, small, rtol=1e-9):
    q, rem = np.polydiv(big, small)
    return q if np.max(np.abs(rem), initial=0.0) <= rtol * np.max(np.abs(big)) else None


def _common_denominator_ss(Kr, Ky):
    """2-input observable-canonical realization of [Kr, Ky] over a common denominator."""
    import control

    dt = Kr.dt if Kr.dt not in (None, True) else Ky.dt
    (nr, dr), (ny, dy) = _tf_coeffs(Kr), _tf_coeffs(Ky)
    den = nums = None
    if dr.size >= dy.size:
        q = _divides(dr, dy)
        if q is not None:
            den, nums = dr, [nr, np.polymul(ny, q)]
    else:
        q = _divides(dy, dr)
        if q is not None:
            den, nums = dy, [np.polymul(nr, q), ny]
    if den is None:
        den = np.polymul(dr, dy)
        nums = [np.polymul(nr, dy), np.polymul(ny, dr)]
    n = den.size - 1
    Dk = np.zeros((1, 2))
    Bk = np.zeros((n, 2))
    for j, num in enumerate(nums):
        if num.size > den.size:
            raise AnalysisError("controller_state_space: the controller is not proper")
        num = np.concatenate([np.zeros(den.size - num.size), num])
        Dk[0, j] = num[0]
        Bk[:, j] = (num - num[0] * den)[1:]
    Ak = np.zeros((n, n))
    Ck = np.zeros((1, n))
    if n:
        Ak[:, 0] = -den[1:]
        Ak[:-1, 1:] = np.eye(n - 1)
        Ck[0, 0] = 1.0
    return control.ss(Ak, Bk, Ck, Dk, dt)


def _minimal(A, B, C, D, rtol=1e-9):
    """Controllable and observable part of (A, B, C, D) (Kalman decomposition by SVD of
    the Krylov matrices; the discarded subspaces are A-invariant)."""
    def reduce(A, B, C):
        n = A.shape[0]
        if n == 0:
            return A, B, C
        blocks, M = [], B
        for _ in range(n):
            blocks.append(M)
            M = A @ M
        K = np.hstack(blocks)
        scale = np.max(np.abs(K)) or 1.0
        U, sv, _ = np.linalg.svd(K / scale)
        r = int(np.sum(sv > rtol * (sv[0] if sv.size else 1.0)))
        if r == n:
            return A, B, C
        Ur = U[:, :r]
        return Ur.T @ A @ Ur, Ur.T @ B, C @ Ur
    A, B, C = reduce(A, B, C)                      # controllable part
    At, Ct, Bt = reduce(A.T, C.T, B.T)             # observable part (dual)
    return At.T, Bt.T, Ct.T, D


def _mats(sys):
    return tuple(np.atleast_2d(np.asarray(M, dtype=float)).reshape(shape)
                 for M, shape in ((sys.A, (sys.nstates, sys.nstates)),
                                  (sys.B, (sys.nstates, sys.ninputs)),
                                  (sys.C, (sys.noutputs, sys.nstates)),
                                  (sys.D, (sys.noutputs, sys.ninputs))))


@dataclass
class LoopPrediction:
    """Discrete-time prediction of a sampled loop (all ``dt = Ts``).

    ``plant``: u[k] -> y[k] (with delay); ``closed_loop``: r[k] -> [y[k], u[k]]
    (outputs ``"y"``, ``"u"``); ``loop_gain``: ``L = -K_y P``, broken at the
    plant input (what an injection at the command measures as ``-c/u``);
    ``sensitivity``: ``1/(1+L)``.
    """

    sample_period: float
    delay: float
    plant: object
    Kr: object
    Ky: object
    closed_loop: object
    loop_gain: object
    sensitivity: object = field(repr=False, default=None)

    @property
    def poles(self):
        return np.linalg.eigvals(np.atleast_2d(self.closed_loop.A)) \
            if self.closed_loop.nstates else np.zeros(0)

    @property
    def stable(self):
        return bool(np.all(np.abs(self.poles) < 1.0))

    def margins(self):
        """(gain margin, phase margin [deg], gm crossover, pm crossover [rad/s]) of the loop
        gain (``control.stability_margins``)."""
        import warnings

        import control
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gm, pm, _, wpc, wgc, _ = control.stability_margins(self.loop_gain, returnall=False)
        return float(gm), float(pm), float(wpc), float(wgc)


def predict_loop(plant, controller, sample_period, delay=0.0, output=None, input=None):
    """Predicted sampled loop of a continuous plant and a discrete controller.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant; if it has several inputs/outputs, `input` and
        `output` select the command and the measured signal by name.
    controller : see :func:`controller_state_space`
    sample_period, delay : float
        Ts and the computation delay (any d >= 0, exact).

    Returns
    -------
    LoopPrediction
    """
    import control

    sys = plant if isinstance(plant, control.StateSpace) else control.ss(plant)
    if output is not None or input is not None:
        oi = sys.output_labels.index(output) if output is not None else 0
        ii = sys.input_labels.index(input) if input is not None else 0
        sys = sys[oi, ii]
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise AnalysisError("predict_loop: select one input and one output of the plant")
    Ts = float(sample_period)
    P = discretize(sys, Ts, delay)
    K = controller_state_space(controller, Ts)
    Kr, Ky = K[0, 0], K[0, 1]
    Ap, Bp, Cp, _ = _mats(P)
    Ac, Bc, Cc, Dc = _mats(K)
    nc = Ac.shape[0]
    Bcr, Bcy = Bc[:, :1], Bc[:, 1:]
    Dr, Dy = Dc[:, :1], Dc[:, 1:]
    # u = Cc xc + Dr r + Dy y, y = Cp xp (P has no feedthrough)
    A = np.block([[Ap + Bp @ Dy @ Cp, Bp @ Cc], [Bcy @ Cp, Ac]])
    B = np.vstack([Bp @ Dr, Bcr])
    C = np.vstack([np.hstack([Cp, np.zeros((1, nc))]), np.hstack([Dy @ Cp, Cc])])
    D = np.vstack([np.zeros((1, 1)), Dr])
    T = control.ss(A, B, C, D, Ts, inputs=["r"], outputs=["y", "u"])
    Lg = -control.series(P, Ky)
    S = control.feedback(control.ss([], [], [], [[1.0]], Ts), Lg)
    return LoopPrediction(Ts, float(delay), P, Kr, Ky, T, Lg, S)


def predict_step(prediction, n_samples, step=1.0, initial=0.0):
    """Predicted step response at the samples: ``(t, y, u)`` with ``t[k] = k*Ts``
    (k = 0 .. n_samples-1) for the reference ``r[k] = step`` from rest, offset by
    `initial` (the model is linear: ``y = initial + step*h``).
    """
    import control

    k = np.arange(int(n_samples))
    t = k * prediction.sample_period
    resp = control.forced_response(prediction.closed_loop, timepts=t,
                                   inputs=np.full(t.size, float(step)))
    yout = np.atleast_2d(resp.outputs)
    return t, initial + yout[0], yout[1]


def evaluate_frequency_response(sys, frequencies, unwrap=True):
    """Magnitude (absolute) and phase [deg] of a SISO LTI system at frequencies [Hz].

    Discrete systems are evaluated at ``z = exp(j 2 pi f dt)``.
    """
    import control

    f = np.asarray(frequencies, dtype=float)
    s = control.ss(sys)
    A, B, C, D = _mats(s)
    w = 2 * np.pi * f
    if s.isdtime(strict=True):
        pts = np.exp(1j * w * float(s.dt))
    else:
        pts = 1j * w
    n = A.shape[0]
    H = np.empty(f.size, dtype=complex)
    for i, p in enumerate(pts):
        H[i] = (C @ np.linalg.solve(p * np.eye(n) - A, B) + D)[0, 0] if n else D[0, 0]
    ph = np.angle(H)
    if unwrap:
        ph = np.unwrap(ph)
    return np.abs(H), np.degrees(ph), H


# --------------------------------------------------------------------------------------
# frequency response by co-simulation
# --------------------------------------------------------------------------------------

def sine_fit(t, y, frequency):
    """Least-squares fit ``y ~ c + Re(X exp(j 2 pi f t))``; returns the complex amplitude X
    (``|X|`` amplitude, ``angle(X)`` phase of a cosine) and the rms residual."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    w = 2 * np.pi * float(frequency)
    M = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(M, y, rcond=None)
    resid = y - M @ coef
    return complex(coef[0], coef[1]), float(np.sqrt(np.mean(resid ** 2)))


@dataclass
class FrequencyResponse:
    """Measured frequency responses at ``frequency`` [Hz] (magnitudes absolute, phases deg).

    ``closed_loop``: reference -> measured output; ``loop_gain``: ``-c/u``
    with c the controller's command and u the command plus the injection.
    Complex values in ``*_complex``; ``residual``: worst relative rms residual
    of the sine fits per frequency.
    """

    frequency: np.ndarray
    closed_loop_mag: np.ndarray
    closed_loop_phase: np.ndarray
    loop_gain_mag: np.ndarray
    loop_gain_phase: np.ndarray
    closed_loop_complex: np.ndarray
    loop_gain_complex: np.ndarray
    residual: np.ndarray


class _Excited:
    """Wraps a controller: a sinusoidal reference offset and/or an additive
    injection at the command; records what it computed."""

    def __init__(self, controller, command, set_reference, frequency, ref_amp, inj_amp):
        self.inner = controller
        self.sample_period = controller.sample_period
        self.command = command
        self.set_reference = set_reference
        self.w = 2 * np.pi * frequency
        self.ref_amp = ref_amp
        self.inj_amp = inj_amp
        self.log = []

    def reset(self):
        if hasattr(self.inner, "reset"):
            self.inner.reset()
        self.log = []

    def __call__(self, t, y):
        r = self.ref_amp * math.sin(self.w * t)
        if self.ref_amp:
            self.set_reference(self.inner, r)
        out = dict(self.inner(t, y))
        c = float(out[self.command])
        d = self.inj_amp * math.sin(self.w * t)
        out[self.command] = c + d
        self.log.append((t, r, c, c + d))
        return out


def _default_set_reference(controller, value):
    for attr in ("setpoint", "reference"):
        if hasattr(controller, attr):
            setattr(controller, attr, value)
            return
    raise AnalysisError(f"measure_frequency_response: cannot set the reference of "
                        f"{controller!r}; pass set_reference=")


def measure_frequency_response(fmu, controller, frequencies, *, measured, command,
                               mode="both", reference_amplitude=0.01,
                               injection_amplitude=0.1, settle_time=0.1, periods=4,
                               min_samples=200, delay=0.0, start_values=None, sensors=(),
                               set_reference=None, output_interval=None):
    """Frequency response of a sampled loop measured by co-simulation.

    For every frequency f one co-simulation runs (:func:`servolab.cosimulate`):
    the reference is ``reference_amplitude * sin(2 pi f t_k)`` (closed loop)
    and/or ``injection_amplitude * sin(2 pi f t_k)`` is added to the command
    (loop gain).  After `settle_time` (or two periods, the larger), sines are
    fitted by least squares over a whole number of periods (at least `periods`
    and `min_samples` samples).  The fits are made on the samples, so the
    result is comparable with the discrete prediction at ``z = exp(j w Ts)``.

    Parameters
    ----------
    measured : str
        Name (in ``result.samples``) of the fed-back measurement.
    command : str
        FMU input the controller drives.
    mode : {"both", "closed_loop", "loop_gain"}
        "both": two separate runs per frequency (reference only, injection only).
    set_reference : callable(controller, value), optional
        How to set the reference; default sets ``controller.setpoint``
        (restored after each run).
    output_interval : float, optional
        Fine trace spacing of the runs; default the sample period (only the
        samples are used).

    Returns
    -------
    FrequencyResponse
    """
    from . import cosim

    f_list = np.asarray(frequencies, dtype=float).ravel()
    if mode not in ("both", "closed_loop", "loop_gain"):
        raise AnalysisError(f"measure_frequency_response: unknown mode {mode!r}")
    Ts = float(controller.sample_period)
    setref = set_reference or _default_set_reference
    nan = complex(math.nan, math.nan)
    T_c = np.full(f_list.size, nan)
    L_c = np.full(f_list.size, nan)
    resid = np.zeros(f_list.size)
    for i, f in enumerate(f_list):
        if not (0 < f < 0.5 / Ts):
            raise AnalysisError(f"measure_frequency_response: frequency {f} Hz outside "
                                f"(0, Nyquist = {0.5 / Ts} Hz)")
        period = 1.0 / f
        n_per = max(int(periods), int(math.ceil(min_samples * Ts / period)))
        t0 = max(settle_time, 2 * period)
        stop = t0 + n_per * period
        runs = []
        if mode in ("both", "closed_loop"):
            runs.append(("T", reference_amplitude, 0.0))
        if mode in ("both", "loop_gain"):
            runs.append(("L", 0.0, injection_amplitude))
        for kind, ra, ia in runs:
            exc = _Excited(controller, command, setref, f, ra, ia)
            saved = getattr(controller, "setpoint", None)
            try:
                res = cosim.cosimulate(fmu, exc, stop_time=stop + 0.5 * Ts,
                                       start_values=start_values, sensors=sensors, delay=delay,
                                       output_interval=output_interval or Ts)
            finally:
                if ra and hasattr(controller, "setpoint"):
                    controller.setpoint = saved
            s = res.samples
            ts = np.asarray(s["time"], dtype=float)
            sel = (ts >= t0 - 1e-12) & (ts < stop - 1e-9 * Ts)
            if kind == "T":
                X, rx = sine_fit(ts[sel], np.asarray(s[measured], float)[sel], f)
                T_c[i] = X / complex(0.0, -ra)     # sin(wt) = Re(-j e^{jwt})
                resid[i] = max(resid[i], rx / max(abs(X), 1e-300))
            else:
                log = np.array(exc.log)
                lt = log[:, 0]
                lsel = (lt >= t0 - 1e-12) & (lt < stop - 1e-9 * Ts)
                Xc, rc = sine_fit(lt[lsel], log[lsel, 2], f)
                Xu, ru = sine_fit(lt[lsel], log[lsel, 3], f)
                L_c[i] = -Xc / Xu
                resid[i] = max(resid[i], rc / max(abs(Xc), 1e-300), ru / max(abs(Xu), 1e-300))
        if hasattr(controller, "reset"):
            controller.reset()
    def mp(H):
        ph = np.angle(H)
        ok = np.isfinite(ph)
        if ok.any():
            ph[ok] = np.unwrap(ph[ok])
        return np.abs(H), np.degrees(ph)
    Tm, Tp = mp(T_c)
    Lm, Lp = mp(L_c)
    return FrequencyResponse(f_list, Tm, Tp, Lm, Lp, T_c, L_c, resid)
