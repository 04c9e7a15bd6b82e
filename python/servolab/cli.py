"""The ``servolab`` command line."""

import argparse
import sys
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


def main(argv=None):
    """Run the command line; returns the exit status."""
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

    args = parser.parse_args(argv)
    try:
        args.run(args)
    except ServoLabError as exc:
        print(f"servolab: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
