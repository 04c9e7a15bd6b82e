"""Speed of the switch-level PWM drive (issue 11), side by side in one run.

Default PWMDrive (20 kHz bipolar PWM, sawtooth, every gate edge a time event, every diode
turn-on/off a state event), 1 s simulated unless ``--stop`` says otherwise:

1. under a 1 kHz Python PI speed loop (``servolab.cosimulate``): real-time factor (target >= 30x,
   aim 60x);
2. the same FMU without the controller: a bare Plant loop of 1 ms doSteps at m = 0.5;
3. fmpy Model Exchange + CVode on the same FMU (m = 0.5, output every 1 ms) -- what a user
   would pick instead; run for ``--me-stop`` (it is slow) and scaled;
4. the compiled exact reference of the same circuit (``pwm_reference.py``: the circuit written by
   hand in C, closed-form 2x2 exponentials per switching interval with per-mode data cached,
   Newton roots -- the physical floor), alone and under the same 1 kHz Python PI controller, and
   the FMU/reference time ratios;
5. AveragedDrive under the same 1 kHz loop (target >= 100x);
6. for comparison, PWMDrive under the loop with ``Vknee = 0.7`` V (a silicon body diode, GateDrive's
   default): the diode across a conducting switch never conducts, so the two diode events per
   period of the default ``Vknee = 0`` are gone -- what those events cost.

rumoca's own ``simulate`` is not compared: rumoca 0.10.2 does not resolve this model's
switching (it ran a fraction of the PWM periods), so it is no anchor (README).

Each figure is the median of ``--repeat`` rounds that run every case once (the machine is
shared: so the cases compared are measured under the same load).

    python benchmarks/pwm_speed.py [--stop 1] [--me-stop 0.02] [--repeat 5]
"""

import argparse
import importlib.util
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import servolab
from servolab import Plant, examples
from servolab.control import PI

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "fmus" / "manifest.toml"


def speed_loop():
    """The 1 kHz PI speed loop of the benchmark."""
    return PI(0.3, 27.0, 1e-3, setpoint=8.0, measurement="w_l", command="m", u_min=-1, u_max=1)


def interleaved(repeat, cases):
    """Median wall time per case and each case's last result, the cases run round by round.

    The machine is shared and its load moves the figures by 2x within minutes: each round runs
    every case once, so the ratios of the medians compare cases measured under the same load.
    """
    times = {name: [] for name in cases}
    out = {}
    for _ in range(repeat):
        for name, fn in cases.items():
            t0 = time.perf_counter()
            out[name] = fn()
            times[name].append(time.perf_counter() - t0)
    return {name: statistics.median(t) for name, t in times.items()}, out


def bare_loop(path, stop, h=1e-3):
    """1 ms doSteps at constant m = 0.5; returns (i, w_m, phi_m) at the end."""
    with Plant.open(path, {"m": 0.5}) as drive:
        for k in range(1, int(round(stop / h)) + 1):
            drive.step_to(k * h)
        return drive.get(["i", "w_m", "phi_m"])


def me_cvode(path, stop):
    """fmpy's Model Exchange with CVode on the same FMU (m = 0.5); None if it fails.

    The output interval is 0.997 ms, not 1 ms: fmpy's CVode fails ("tout too close to t0")
    when an output point falls on a PWM period boundary (a time event).
    """
    from fmpy import simulate_fmu
    try:
        return simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode", stop_time=stop,
                            output_interval=0.997e-3, start_values={"m": 0.5}, output=["i", "w_m", "phi_m"])
    except Exception as exc:   # fmpy raises bare Exceptions (CVode "tout too close to t0")
        print(f"  fmpy ME + CVode failed: {exc}")
        return None


def load_reference():
    """benchmarks/pwm_reference.py (the compiled exact reference) as a module."""
    spec = importlib.util.spec_from_file_location("pwm_reference", ROOT / "benchmarks" / "pwm_reference.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["pwm_reference"] = module
    spec.loader.exec_module(module)
    return module


def reference_loop(reference, stop, h=1e-3):
    """The compiled reference under the benchmark's PI loop, sampled as cosimulate samples."""
    controller, plant, w_m = speed_loop(), reference.Reference(), 0.0
    for k in range(int(round(stop / h))):
        m = controller(k * h, {"w_l": w_m / plant.gear})["m"]
        w_m = plant.advance_to((k + 1) * h, m)
    return w_m / plant.gear


def main(argv=None):
    """Run the benchmark and print the table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, default=1.0, help="simulated time of the loops [s]")
    ap.add_argument("--me-stop", type=float, default=0.02, help="simulated time of fmpy ME + CVode [s]")
    ap.add_argument("--repeat", type=int, default=5, help="rounds (every case once per round)")
    args = ap.parse_args(argv)
    pwm = examples.plant_fmu("PWMDrive", MANIFEST)
    avg = examples.plant_fmu("AveragedDrive", MANIFEST)
    stop, rep = args.stop, args.repeat

    reference = load_reference()
    reference.simulate(1e-3, 0.5)   # compiled outside the timing
    t, out = interleaved(rep, {
        "loop": lambda: servolab.cosimulate(pwm, speed_loop(), stop_time=stop, output_interval=1e-3),
        "bare": lambda: bare_loop(pwm, stop),
        "avg": lambda: servolab.cosimulate(avg, speed_loop(), stop_time=stop, output_interval=1e-3),
        "knee": lambda: servolab.cosimulate(pwm, speed_loop(), stop_time=stop, start_values={"Vknee": 0.7},
                                            output_interval=1e-3),
        "ref": lambda: reference.simulate(stop, 0.5),
        "ref_loop": lambda: reference_loop(reference, stop)})
    t0 = time.perf_counter()
    me = me_cvode(pwm, args.me_stop)   # once: it is slow
    t_me = time.perf_counter() - t0
    rows = [("PWMDrive + 1 kHz Python PI loop (cosimulate)", t["loop"], stop, ">= 30x (aim 60x)"),
            ("PWMDrive bare Plant loop, 1 ms doSteps, m = 0.5", t["bare"], stop, ""),
            ("fmpy ME + CVode on the same FMU, m = 0.5", t_me if me is not None else float("nan"),
             args.me_stop, ""),
            ("compiled exact reference (C), m = 0.5", t["ref"], stop, ""),
            ("compiled exact reference + the same PI loop", t["ref_loop"], stop, ""),
            ("AveragedDrive + 1 kHz Python PI loop", t["avg"], stop, ">= 100x"),
            ("PWMDrive + PI loop, Vknee = 0.7 V (no diode events)", t["knee"], stop, "")]
    print(f"{'case':52s} {'sim [s]':>8s} {'wall [s]':>9s} {'x real time':>12s}  target")
    for name, wall, simulated, target in rows:
        print(f"{name:52s} {simulated:8.3g} {wall:9.4f} {simulated / wall:12.3g}  {target}")
    print(f"PI loop final w_l = {out['loop'].samples['w_l'][-1]:.6g} rad/s (reference under the same loop "
          f"{out['ref_loop']:.6g}; AveragedDrive {out['avg'].samples['w_l'][-1]:.6g})")
    if me is not None:
        faster = (t_me / args.me_stop) / (t["bare"] / stop)
        print(f"FMU CS vs fmpy ME + CVode per simulated second: {faster:.1f}x faster")
    y_bare, y_ref = np.asarray(out["bare"]), np.asarray(out["ref"])
    print(f"FMU / compiled reference time: bare {t['bare'] / t['ref']:.2f}, under the PI loop "
          f"{t['loop'] / t['ref_loop']:.2f}; final (i, w_m, phi_m) relative difference "
          f"{np.max(np.abs(y_bare - y_ref) / np.abs(y_ref)):.2e}")
    return {f"rtf_{name}": stop / wall for name, wall in t.items()}


if __name__ == "__main__":
    main()
