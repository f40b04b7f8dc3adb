"""``flexbody sweep SCENE --vary KEY=SPEC [--vary KEY=SPEC ...] -o OUTDIR``.

A parameter study of one scene on one model, in one process: the grid is the product of
the keys' values (:mod:`flexbody.dynamics.sweep_grid`), every point checked as a scene
file and bound to the model before anything runs (:func:`flexbody.dynamics.sweep.plan_sweep`),
then integrated with both theories where the scene compares them, runs of one time grid
advanced together (:func:`flexbody.dynamics.sweep.run_sweep`).  Writes ``sweep.csv``
(one row per point and theory), ``sweep.h5`` with ``--keep-histories`` and the map
``sweep.png`` (one or two numeric keys).  The model is used as it is: a value that would
need another model is refused, never rebuilt.  Exit 0 when every run ran, diverged ones
included (they are what a map shows; ``diverged`` says which).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

__all__ = ["DESCRIPTION", "HELP", "NAME", "SWEEP_FILES", "add_args", "handle"]

NAME = "sweep"
HELP = "run a scene over a grid of key values (one model, one process, batched)"
DESCRIPTION = (
    "Run SCENE at every point of a grid of scene-key values and write OUTDIR/sweep.csv "
    "(one row per point and theory: the keys, theory, <point>_peak, <point>_peak_mises where "
    "the model has stress at the point, diverged, diverged_at, verdicts), the map sweep.png "
    "and, with --keep-histories, sweep.h5. KEY is a scene key "
    "by its table path (motion.final_rate, motion.rise_time, motion.axis, scene.duration, "
    "scene.n_modes, integrator.dt, ...); SPEC is start:stop:count (both ends included), "
    "log:start:stop:count, a list a,b,c, or vectors '[a,b,c];[d,e,f]'. The grid is the "
    "product of the keys. The model is used as it is (build it with `flexbody build` or "
    "`flexbody run` first)."
)
#: Files ``sweep`` may write into its output folder.
SWEEP_FILES = ("sweep.csv", "sweep.h5", "sweep.png")
#: Seconds between progress lines when stderr is not a terminal.
_PROGRESS_EVERY = 5.0


def add_args(parser: argparse.ArgumentParser) -> None:
    """``SCENE --vary KEY=SPEC ... [-o OUTDIR] [--keep-histories] [--no-plots]``."""
    parser.add_argument("scene", metavar="SCENE", help="scene file, or a name in scenes/")
    parser.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="KEY=SPEC",
        help="a scene key and its values, e.g. motion.final_rate=0:10:41, "
        "motion.rise_time=log:1:100:20, scene.n_modes=2,4,8, motion.axis='[0,0,1];[0,1,0]' "
        "(repeat for a grid)",
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        metavar="OUTDIR",
        help="results folder (default: ./<scene file name>_sweep)",
    )
    parser.add_argument(
        "--keep-histories",
        action="store_true",
        help="also write sweep.h5: every run's times, modal coordinates and point displacements",
    )
    parser.add_argument("--no-plots", action="store_true", help="no sweep.png (and no matplotlib)")


class _Progress:
    """Runs done and the time left, on stderr: in place on a terminal, else a line every
    few seconds."""

    def __init__(self, estimate: float) -> None:
        self.estimate = estimate
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, done: int, total: int, elapsed: float) -> None:
        now = time.perf_counter()
        final = done == total
        if not final and now - self.last < (0.2 if self.tty else _PROGRESS_EVERY):
            return
        self.last = now
        left = elapsed / done * (total - done) if done else self.estimate
        text = f"  runs {done}/{total}, {elapsed:.1f} s, about {left:.1f} s left"
        if self.tty:
            print(f"\r{text}   ", end="\n" if final else "", file=sys.stderr, flush=True)
        elif not final:
            print(text, file=sys.stderr, flush=True)


def handle(args: argparse.Namespace) -> int:
    """Plan (every refusal first), run, write; exit code."""
    from flexbody.core.atomic import check_output_folder
    from flexbody.dynamics.scene_file import load_scene_file
    from flexbody.dynamics.sweep import format_duration, plan_sweep, run_sweep, write_sweep

    from .run import resolve_scene, warn_stale_model
    from .shipped import redirect_installed_model

    path = resolve_scene(args.scene)
    as_written = load_scene_file(path)
    scene = redirect_installed_model(as_written)  # an installed scene's model is in ./out
    warn_stale_model(scene, "flexbody sweep")
    model = None
    if scene is not as_written and not scene.has_bodies:
        if not scene.model_path.is_file():
            from flexbody.core.errors import SceneError

            raise SceneError(
                f"scene {path.name} is an installed one and its model {scene.model_path} does "
                f"not exist; fix: `flexbody run {path.stem}` builds it there first"
            )
        from flexbody.core.model import read_model

        model = read_model(scene.model_path)
    output = args.output if args.output is not None else Path.cwd() / f"{scene.path.stem}_sweep"
    inputs = [scene.path, scene.model_path, scene.motion_file, scene.spec_path]
    check_output_folder(output, inputs=inputs, names=SWEEP_FILES)
    plan = plan_sweep(path, args.vary, keep_histories=args.keep_histories, model=model)
    shape = " × ".join(str(len(v.values)) for v in plan.varies)
    theories = "/".join(plan.scenes[0].theories)
    print(
        f"sweep {scene.path.name}: {len(plan.points)} points ({shape}), {plan.n_runs} runs "
        f"({theories}), {plan.n_scene_steps:,} steps in all on {plan.scenes[0].n_modes} modes; "
        f"estimated {format_duration(plan.estimate_s)}",
        file=sys.stderr,
        flush=True,
    )
    result = run_sweep(plan, progress=_Progress(plan.estimate_s))
    files = write_sweep(output, result)
    if not args.no_plots:
        from flexbody.dynamics.sweep_plot import write_sweep_plot

        files.update(write_sweep_plot(output, result))
    diverged: dict[str, int] = {}
    for run in result.runs:
        if run.diverged:
            diverged[run.theory] = diverged.get(run.theory, 0) + 1
    said = ", ".join(f"{theory} {n}" for theory, n in diverged.items()) or "none"
    print(
        f"{len(result.runs)} runs in {result.info['wall_s']:.2f} s "
        f"({result.info['batched_runs']} batched); diverged: {said}"
    )
    calm = [run for run in result.runs if not run.diverged]
    unformed = [
        name
        for name in result.stress_point_names
        if calm and all(not math.isfinite(run.peak_stress.get(name, math.nan)) for run in calm)
    ]
    if unformed:
        print(
            f"  {', '.join(f'{n}_peak_mises' for n in unformed)}: nan — no run formed a "
            "finite stress there (a beam section given without extreme fibres cy, cz: "
            "docs/sweep.md)"
        )
    for name, written in files.items():
        print(f"  {name}: {written}")
    return 0
