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

    python benchmarks/pwm_speed.py [--stop 1] [--me-stop 0.02] [--repeat 3]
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


def median_of(repeat, fn):
    """Median wall time of ``repeat`` calls and the last result (the machine is shared)."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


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
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    pwm = examples.plant_fmu("PWMDrive", MANIFEST)
    avg = examples.plant_fmu("AveragedDrive", MANIFEST)
    stop, rep = args.stop, args.repeat

    t_loop, res = median_of(rep, lambda: servolab.cosimulate(pwm, speed_loop(), stop_time=stop,
                                                             output_interval=1e-3))
    t_bare, y_bare = median_of(rep, lambda: bare_loop(pwm, stop))
    t_avg, res_avg = median_of(rep, lambda: servolab.cosimulate(avg, speed_loop(), stop_time=stop,
                                                                output_interval=1e-3))
    t_knee, _ = median_of(rep, lambda: servolab.cosimulate(pwm, speed_loop(), stop_time=stop,
                                                           start_values={"Vknee": 0.7}, output_interval=1e-3))
    t_me, me = median_of(1, lambda: me_cvode(pwm, args.me_stop))
    reference = load_reference()
    reference.simulate(1e-3, 0.5)   # compiled outside the timing
    t_ref, y_ref = median_of(rep, lambda: reference.simulate(stop, 0.5))
    t_ref_loop, w_ref_loop = median_of(rep, lambda: reference_loop(reference, stop))
    rows = [("PWMDrive + 1 kHz Python PI loop (cosimulate)", t_loop, stop, ">= 30x (aim 60x)"),
            ("PWMDrive bare Plant loop, 1 ms doSteps, m = 0.5", t_bare, stop, ""),
            ("fmpy ME + CVode on the same FMU, m = 0.5", t_me if me is not None else float("nan"),
             args.me_stop, ""),
            ("compiled exact reference (C), m = 0.5", t_ref, stop, ""),
            ("compiled exact reference + the same PI loop", t_ref_loop, stop, ""),
            ("AveragedDrive + 1 kHz Python PI loop", t_avg, stop, ">= 100x"),
            ("PWMDrive + PI loop, Vknee = 0.7 V (no diode events)", t_knee, stop, "")]
    print(f"{'case':52s} {'sim [s]':>8s} {'wall [s]':>9s} {'x real time':>12s}  target")
    for name, wall, simulated, target in rows:
        print(f"{name:52s} {simulated:8.3g} {wall:9.4f} {simulated / wall:12.3g}  {target}")
    print(f"PI loop final w_l = {res.samples['w_l'][-1]:.6g} rad/s (reference under the same loop "
          f"{w_ref_loop:.6g}; AveragedDrive {res_avg.samples['w_l'][-1]:.6g})")
    if me is not None:
        print(f"FMU CS vs fmpy ME + CVode per simulated second: {(t_me / args.me_stop) / (t_bare / stop):.1f}x faster")
    print(f"FMU / compiled reference time: bare {t_bare / t_ref:.2f}, under the PI loop {t_loop / t_ref_loop:.2f}; "
          f"final (i, w_m, phi_m) relative difference "
          f"{np.max(np.abs(np.asarray(y_bare) - np.asarray(y_ref)) / np.abs(np.asarray(y_ref))):.2e}")
    return {"rtf_loop": stop / t_loop, "rtf_bare": stop / t_bare, "rtf_avg": stop / t_avg,
            "rtf_knee": stop / t_knee, "rtf_reference_loop": stop / t_ref_loop}


if __name__ == "__main__":
    main()
