"""The ``servolab`` command line."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import ServoLabError

__all__ = ["main"]


def _build(args):
    from .compiler.manifest import build_all
    from .compiler.packaging import build_fmu

    if args.source is None:
        if args.model or args.out:
            raise ServoLabError("--model and --out need a FILE.mo or DIR to build from")
        build_all(args.manifest, force=args.force)
        return
    if not args.model:
        raise ServoLabError("--model Qualified.Name is required with a FILE.mo or DIR")
    path = build_fmu(args.source, args.model, args.out or ".")
    print(f"built {path}")


def _demo(args):
    from .compiler.manifest import build_all
    from .examples import voltage_drive_step

    fmus = build_all(args.manifest)
    fmu = next(p for p in fmus if p.name == "VoltageDrive.fmu")
    voltage_drive_step(fmu, args.out, u=args.u)
    print(f"wrote {Path(args.out) / 'voltage_drive_step.png'} and voltage_drive_step.csv")


def _regress(args):
    from .regression import regress

    if args.force and not args.update:
        raise ServoLabError("--force only applies with --update")
    status = regress(args.cases, only=args.only, update=args.update, force=args.force,
                     report=args.report, junit=args.junit, manifest=args.manifest)
    if status:
        raise SystemExit(status)


def _sweep(args):
    from .sim.sweep_run import run_spec

    run_spec(args.spec, args.out, workers=args.workers, scheduler=args.scheduler,
             dask_local=args.dask_local, serial=args.serial, resume=args.resume,
             fresh=args.fresh, rerun_failed=args.rerun_failed, progress=not args.no_progress)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Sub-commands: ``build`` (all plants of the manifest, or one model with
    ``--model``), ``demo`` (build, co-simulate a VoltageDrive voltage
    step, plot it), ``regress`` and ``sweep`` (a parameter sweep from a TOML
    file).  A :class:`~servolab.ServoLabError` is printed as one
    line ``servolab: error: ...`` on stderr instead of a traceback.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 on success, 1 after a servolab error, 130 when
        interrupted (argparse exits with 2 on bad arguments).
    """
    parser = argparse.ArgumentParser(prog="servolab", description="Robot joint drives as Modelica FMUs.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="build FMUs (all plants of fmus/manifest.toml, or one model)")
    p.add_argument("source", nargs="?", help="a .mo file or a package directory")
    p.add_argument("--model", help="qualified name of the model to build, e.g. ServoLab.Plants.VoltageDrive")
    p.add_argument("--out", help="output directory (default: the working directory)")
    p.add_argument("--manifest", help="manifest to build from (default: fmus/manifest.toml found upwards)")
    p.add_argument("--force", action="store_true", help="rebuild even if the sources did not change")
    p.set_defaults(run=_build)

    p = sub.add_parser("demo", help="build the FMUs, co-simulate a VoltageDrive voltage step, plot it")
    p.add_argument("--out", default="out", help="output directory (default: out)")
    p.add_argument("--u", type=float, default=12.0, help="armature voltage step [V]")
    p.add_argument("--manifest", help="manifest (default: fmus/manifest.toml found upwards)")
    p.set_defaults(run=_demo)

    p = sub.add_parser("regress", help="run regression cases against reference traces")
    p.add_argument("cases", nargs="?", help="cases file (default: regression/cases.toml found upwards)")
    p.add_argument("--only", nargs="+", metavar="NAME", help="run only these cases")
    p.add_argument("--update", action="store_true", help="rewrite the regression references from this run")
    p.add_argument("--force", action="store_true",
                   help="with --update: also overwrite independent references")
    p.add_argument("--report", metavar="DIR", help="write index.html and PNGs of failing signals")
    p.add_argument("--junit", metavar="FILE", help="write JUnit XML (one test case per case and signal)")
    p.add_argument("--manifest", help="manifest to build model cases from (overrides the cases file's)")
    p.set_defaults(run=_regress)

    p = sub.add_parser("sweep", help="run a parameter sweep described by a TOML file")
    p.add_argument("spec", help="the sweep file (see the README, 'Parameter sweeps')")
    p.add_argument("--out", required=True, help="output directory: the store, results.csv/.parquet, plots")
    p.add_argument("--workers", type=int, help="worker processes (default: the machine's cores)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler")
    where.add_argument("--dask-local", type=int, metavar="N", help="run on a Dask LocalCluster of N workers")
    where.add_argument("--serial", action="store_true", help="run in this process")
    p.add_argument("--resume", action="store_true", help="continue the sweep stored in --out")
    p.add_argument("--fresh", action="store_true", help="start the sweep stored in --out over")
    p.add_argument("--rerun-failed", action="store_true", help="with --resume: run failed points again")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=_sweep)

    args = parser.parse_args(argv)
    try:
        args.run(args)
    except ServoLabError as exc:
        print(f"servolab: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # the output went to a reader that stopped (`servolab regress | head`): no traceback,
        # and stdout on /dev/null so that the interpreter's final flush does not raise again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return 0


if __name__ == "__main__":
    sys.exit(main())
