"""Command line of the dynamics package: ``python -m dynamics`` / ``flexbody-dynamics``.

Subcommands (each handler only parses, calls the library and prints):

- ``run SCENE.toml -o OUTDIR``: simulate a scene, write results and plots;
- ``inspect MODEL.h5``: describe a model file;
- ``example simple -o OUTDIR``: the paper's Sec. II two-rod example;
- ``campbell MODEL.h5 --spin-axis X Y Z (--max-speed W [--n-speeds N] | --speeds A,B,C)
  -o OUTDIR``;
- ``export MODEL.h5 --to mbdyn -o body.fem``: MBDyn's modal-element file.

Every :class:`~dynamics.errors.FlexbodyError` (and an OS error such as an
unwritable output folder) is printed as one line on stderr with exit code 2;
no traceback is shown.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import FlexbodyError, SceneError

__all__ = ["EXIT_USER_ERROR", "build_parser", "main"]

#: Exit code for invalid input (same as argparse's usage errors).
EXIT_USER_ERROR = 2
_PROG = "flexbody-dynamics"


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 2:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 2")
    return value


# ----------------------------------------------------------------- handlers
def _print_companion_plot(path: Path) -> None:
    """Mention the PNG written next to a CSV (``simple.png``, ``campbell.png``)."""
    plot = Path(path).with_suffix(".png")
    if plot.is_file():
        print(f"  and {plot}")


def _cmd_run(args: argparse.Namespace) -> int:
    from .scene import load_scene

    scene = load_scene(args.scene)
    if args.dt is not None:
        import dataclasses

        if not args.dt > 0:
            raise SceneError(f"--dt must be > 0, got {args.dt}")
        scene = dataclasses.replace(
            scene, integrator=dataclasses.replace(scene.integrator, dt=args.dt)
        )
    # Imported only now so that `--help`, `inspect` and scene errors need
    # neither the engine nor matplotlib.
    from .plotting import write_plots
    from .report import format_run_summary
    from .results import run_scene, write_results

    run = run_scene(scene)
    frames = args.paraview_frames if args.paraview else None
    files = write_results(args.output, run, paraview_frames=frames)
    files.update(write_plots(args.output, run))
    print(format_run_summary(run, files))
    return 0


def _cmd_inspect(args: argparse.Namespace) -> int:
    from .model import read_model
    from .report import format_model_summary

    print(format_model_summary(read_model(args.model), args.model))
    return 0


def _cmd_example(args: argparse.Namespace) -> int:
    from .examples import write_simple_example

    path = write_simple_example(args.output)
    print(f"example {args.name}: wrote {path}")
    _print_companion_plot(path)
    return 0


def _cmd_campbell(args: argparse.Namespace) -> int:
    import numpy as np

    from . import campbell
    from .model import read_model

    axis = np.array(args.spin_axis, dtype=float)
    if not np.any(axis):
        raise argparse.ArgumentTypeError("--spin-axis must not be the zero vector")
    if (args.speeds is None) == (args.max_speed is None):
        raise argparse.ArgumentTypeError("give either --max-speed or --speeds (one of them)")
    if args.speeds is not None and args.n_speeds is not None:
        raise argparse.ArgumentTypeError("--n-speeds goes with --max-speed, not with --speeds")
    extra = {} if args.n_speeds is None else {"n_speeds": args.n_speeds}
    if args.speeds is not None:
        extra["speeds"] = campbell.parse_speeds(args.speeds)
    model = read_model(args.model)
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        path = campbell.write_campbell(model, axis, args.max_speed, args.output, **extra)
    for warning in caught:
        print(f"warning: {warning.message}", file=sys.stderr)
    print(f"campbell diagram: wrote {path}")
    _print_companion_plot(path)
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from .interop.mbdyn import MBDYN_STRESS_STIFFENING_NAMES, write_mbdyn_fem
    from .model import read_model

    model = read_model(args.model)
    done = write_mbdyn_fem(
        model,
        args.output,
        title=Path(args.model).name,
        require_stress_stiffening=args.require_stress_stiffening,
    )
    print(
        f"export mbdyn: wrote {done.path} ({done.n_nodes} nodes, {done.n_modes} modes, "
        f"stress-stiffening tags {list(done.stress_stiffening_tags)})"
    )
    for tag, why in done.omitted_tags.items():
        print(f"  warning: tag {tag} {MBDYN_STRESS_STIFFENING_NAMES[tag - 1]} left out: {why}")
    return 0


# ------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    """The argument parser with its subcommands."""
    parser = argparse.ArgumentParser(
        prog=_PROG,
        description="Simulate flexible bodies in large motion with motion stiffness "
        "(Banerjee & Dickens 1990). Also available as `python -m dynamics`.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="simulate a scene file, write results and plots")
    p.add_argument(
        "scene", type=Path, metavar="SCENE.toml", help="scene file (docs/scene-format.md)"
    )
    p.add_argument(
        "-o", "--output", type=Path, required=True, metavar="OUTDIR", help="output folder"
    )
    p.add_argument(
        "--dt", type=float, help="override the scene's [integrator] dt (fixed-step methods)"
    )
    p.add_argument(
        "--paraview",
        action="store_true",
        help="also write body.xdmf + body.h5: the deformed body in its rigid motion",
    )
    p.add_argument(
        "--paraview-frames", type=_count, default=200, metavar="N", help="frames (default 200)"
    )
    p.set_defaults(handler=_cmd_run)

    p = sub.add_parser("inspect", help="describe a model file")
    p.add_argument("model", type=Path, metavar="MODEL.h5")
    p.set_defaults(handler=_cmd_inspect)

    p = sub.add_parser("example", help="run a built-in example of the paper")
    p.add_argument("name", choices=["simple"], help="simple: the two-rod example of Sec. II")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR")
    p.set_defaults(handler=_cmd_example)

    p = sub.add_parser(
        "campbell",
        help="natural frequencies against spin speed, modes tracked by identity",
        description="Frequencies of the modes about a steady spin (O fixed), present and "
        "conventional theory. Writes campbell.csv (one row per theory, speed and mode: "
        "frequency, growth rate, stability, dominant direction, energy fractions) and "
        "campbell.png. Modes keep their number across speeds by eigenvector continuity.",
    )
    p.add_argument("model", type=Path, metavar="MODEL.h5", help="model file to analyse")
    p.add_argument(
        "--spin-axis",
        type=_finite_float,
        nargs=3,
        required=True,
        metavar=("X", "Y", "Z"),
        help="spin axis in body components (normalized; its sense gives the spin's)",
    )
    p.add_argument(
        "--max-speed",
        type=_positive_float,
        metavar="W",
        help="largest spin rate [rad/time]: speeds 0..W, evenly spaced (see --n-speeds)",
    )
    p.add_argument(
        "--speeds",
        metavar="A,B,C",
        help="the spin rates themselves [rad/time], comma-separated, in order "
        "(instead of --max-speed)",
    )
    p.add_argument(
        "--n-speeds",
        type=_count,
        default=None,
        metavar="N",
        help="number of speeds with --max-speed (default 41; more gives safer mode tracking)",
    )
    p.add_argument(
        "-o", "--output", type=Path, required=True, metavar="OUTDIR", help="output folder"
    )
    p.set_defaults(handler=_cmd_campbell)

    p = sub.add_parser("export", help="write a model for another code (MBDyn's modal .fem)")
    p.add_argument("model", type=Path, metavar="MODEL.h5")
    p.add_argument("--to", choices=["mbdyn"], required=True, help="target format")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.fem")
    p.add_argument(
        "--require-stress-stiffening",
        action="store_true",
        help="fail instead of leaving out group-19 matrices the model cannot form",
    )
    p.set_defaults(handler=_cmd_export)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 success, 2 invalid input).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except argparse.ArgumentTypeError as exc:
        parser.print_usage(sys.stderr)
        print(f"{_PROG}: error: {exc}", file=sys.stderr)
    except FlexbodyError as exc:
        print(f"{_PROG}: error: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"{_PROG}: error: {exc}", file=sys.stderr)
    return EXIT_USER_ERROR
