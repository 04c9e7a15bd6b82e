"""Speed of the PWM plants (issue 4), side by side in one run.

1. PWMDrive (20 kHz bipolar PWM, every edge an event) under a 1 kHz PI speed loop
   (``servolab.cosimulate``), 1 s simulated: real-time factor (target >= 1x, aim 5x).
   Also a bare Plant step loop with 1 ms steps (no controller), for the master's share.
2. The same Modelica model with rumoca's own ``simulate`` (constant m = 0.5, output
   interval 1e-4 s, a short interval since it is slow) against the PWMDrive FMU on the
   same task (constant m, 1e-4 s steps): wall time per simulated second (target >= 60x).
   rumoca's result is checked too: the number of PWM periods it ran (pwm.k) and its
   mean current against the FMU's.
3. AveragedDrive under the same 1 kHz loop: real-time factor (target >= 50x).

    python benchmarks/pwm_speed.py [--rumoca-interval 0.01] [--repeat 3]
"""

import argparse
import time
from pathlib import Path

import numpy as np

import servolab
from servolab import Plant, examples
from servolab.control import PI

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "fmus" / "manifest.toml"

WRAPPER = "model W\n  ServoLab.Plants.PWMDrive p(m=0.5, tau_ext=0);\nend W;\n"


def speed_loop():
    return PI(0.3, 27.0, 1e-3, setpoint=8.0, measurement="w_l", command="m", u_min=-1, u_max=1)


def best_of(repeat, fn):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def fmu_constant_m(path, stop, dt=1e-4, m=0.5):
    with Plant.open(path, dict(m=m)) as d:
        n = int(round(stop / dt))
        y = d.sample(np.arange(1, n + 1) * dt, ["i", "w_m"])
    return y


def bare_loop(path, stop, h=1e-3):
    with Plant.open(path, dict(m=0.5)) as d:
        for k in range(1, int(round(stop / h)) + 1):
            d.step_to(k * h)
        return d.get(["w_l"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, default=1.0, help="simulated time of the loops [s]")
    ap.add_argument("--rumoca-interval", type=float, default=0.01,
                    help="simulated time of the rumoca comparison [s]")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    pwm = examples.plant_fmu("PWMDrive", MANIFEST)
    avg = examples.plant_fmu("AveragedDrive", MANIFEST)
    stop = args.stop

    t_pwm, res = best_of(args.repeat, lambda: servolab.cosimulate(pwm, speed_loop(), stop_time=stop,
                                                               output_interval=1e-3))
    t_bare, _ = best_of(args.repeat, lambda: bare_loop(pwm, stop))
    t_avg, res_avg = best_of(args.repeat, lambda: servolab.cosimulate(avg, speed_loop(),
                                                                   stop_time=stop,
                                                                   output_interval=1e-3))
    rtf_pwm, rtf_bare, rtf_avg = stop / t_pwm, stop / t_bare, stop / t_avg

    import rumoca
    T = args.rumoca_interval
    session = rumoca.Session(roots=[str(ROOT / "modelica")])
    t0 = time.perf_counter()
    model = session.loads(WRAPPER, model="W", filename="W.mo")
    t_load = time.perf_counter() - t0
    t_rum, rres = best_of(1, lambda: model.simulate(t=(0.0, T), dt=1e-4))
    d = rres.to_dict()
    k_end = float(np.asarray(d["data"].get("p.pwm.k", [np.nan]))[-1])
    i_rum = np.asarray(d["data"]["p.i"], float)
    t_fmu_c, y = best_of(args.repeat, lambda: fmu_constant_m(pwm, T))
    per_s_rum, per_s_fmu = t_rum / T, t_fmu_c / T

    print(f"PWMDrive, {stop:g} s, 20 kHz PWM, PI speed loop at 1 kHz (cosimulate): "
          f"{t_pwm:.3f} s wall -> real-time factor {rtf_pwm:.2f}x (target >= 1x, aim 5x); "
          f"final w_l = {res.samples['w_l'][-1]:.4g} rad/s")
    print(f"PWMDrive, bare Plant loop, 1 ms doSteps, m = 0.5: {t_bare:.3f} s wall -> "
          f"{rtf_bare:.2f}x real time")
    print(f"AveragedDrive, same loop: {t_avg:.4f} s wall -> real-time factor {rtf_avg:.1f}x "
          f"(target >= 50x); final w_l = {res_avg.samples['w_l'][-1]:.4g} rad/s")
    print(f"rumoca {rumoca.version() if callable(getattr(rumoca, 'version', None)) else ''} "
          f"simulate, {T:g} s, dt = 1e-4: load {t_load:.2f} s, simulate {t_rum:.3f} s -> "
          f"{per_s_rum:.3g} s per simulated second")
    print(f"PWMDrive FMU, same task (constant m = 0.5, 1e-4 s steps): {t_fmu_c:.4f} s -> "
          f"{per_s_fmu:.3g} s per simulated second")
    print(f"ratio rumoca / FMU per simulated second: {per_s_rum / per_s_fmu:.3g}x (target >= 60x)")
    print(f"  rumoca ran {k_end:g} PWM periods (expected {T * 20e3:g}); mean i rumoca "
          f"{i_rum.mean():.4g} A vs FMU {y[:, 0].mean():.4g} A"
          + ("  <- rumoca does not resolve the PWM switching" if not k_end > T * 20e3 * 0.9
             else ""))
    return {"rtf_pwm": rtf_pwm, "rtf_bare": rtf_bare, "rtf_avg": rtf_avg,
            "rumoca_ratio": per_s_rum / per_s_fmu, "rumoca_periods": k_end}


if __name__ == "__main__":
    main()
