"""``flexbody run SCENE [-o OUTDIR] [--rebuild | --no-rebuild] [--dt DT] [--force] ...``.

Build the scene's model if it is stale, then simulate and plot.  The scene file is read
and validated first (:func:`flexbody.dynamics.scene_file.load_scene_file`, no model
needed), the output folder and the model path are checked next, and only then does any
work start.  Staleness is judged by content (:func:`build_reasons`, the model's
``/build`` record): the model (``[scene] model``) is rebuilt from ``[scene] spec`` when
it is missing, when the spec's or its geometry's bytes differ from those it was built
from (with ``fidelity = "auto"`` also the scene's and its motion table's, since the
choice depends on them), when it was built by another minor version of flexbody, and
when it lacks second-order matrices for the scene's output points.  A copy made with
``cp -p`` or ``rsync -a`` is not rebuilt; a schema-1 model (no record) is judged by file
times, with a note.  ``fidelity = "auto"`` also supplies the time step (stored in the
record with its reason) unless the scene sets ``[integrator] dt``.  ``--no-rebuild``
simulates the model as it is (a model built elsewhere; no FEniCSx or gmsh needed).
Exit 3 when the primary theory's response diverged (results written, with the verdicts;
docs/validity.md).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

from .common import (
    EXIT_DIVERGED,
    PARAVIEW_FILES,
    PROG,
    RESULT_FILES,
    add_output_arguments,
    add_time_step_arguments,
)

__all__ = [
    "HELP",
    "NAME",
    "add_args",
    "body_scene",
    "build_reasons",
    "default_output",
    "handle",
    "lacks_point_matrices",
    "resolve_scene",
    "load_named_scene",
    "run_pipeline",
    "simulate_scene",
    "stale_by_file_times",
    "warn_stale_model",
]

NAME = "run"
HELP = "build the scene's model if stale, simulate, plot"
DESCRIPTION = (
    "Build the model of the scene's [scene] spec if it is missing or older than its inputs "
    '(fidelity = "auto": chosen for the scene\'s tolerance), then simulate and plot. '
    "SCENE is a scene file or a name in scenes/. With --no-rebuild the model is simulated "
    "as it is."
)

#: What ``--animate`` writes into the output folder (flexbody.dynamics.animation).
ANIMATION_FILE = "animation.gif"


def add_args(parser: argparse.ArgumentParser) -> None:
    """``SCENE [-o OUTDIR] [--rebuild | --no-rebuild]`` and the time-step/output options."""
    parser.add_argument("scene", metavar="SCENE", help="scene file, or a name in scenes/")
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        metavar="OUTDIR",
        help="results folder (default: ./<scene file name without .toml>)",
    )
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--rebuild", action="store_true", help="rebuild the model regardless")
    group.add_argument(
        "--no-rebuild",
        action="store_true",
        help="simulate the model file as it is, never build it (a model built elsewhere)",
    )
    add_time_step_arguments(parser)
    add_output_arguments(parser)
    parser.add_argument(
        "--animate",
        action="store_true",
        help=f"also write {ANIMATION_FILE}: the deformed body in B's motion, both theories "
        "side by side, deformation scale stated (needs Pillow)",
    )


#: Frames of ``--paraview`` when ``--paraview-frames`` does not say.
DEFAULT_PARAVIEW_FRAMES = 200


def handle(args: argparse.Namespace) -> int:
    """Parsed arguments → :func:`run_pipeline`."""
    if args.paraview_frames is not None and not args.paraview:
        raise argparse.ArgumentTypeError(
            "--paraview-frames goes with --paraview (it sets that output's frame count)"
        )
    return run_pipeline(
        args.scene,
        args.output,
        rebuild=args.rebuild,
        build=not args.no_rebuild,
        dt=args.dt,
        force=args.force,
        paraview_frames=(args.paraview_frames or DEFAULT_PARAVIEW_FRAMES)
        if args.paraview
        else None,
        plots=not args.no_plots,
        animate=args.animate,
    )


def resolve_scene(name: str | Path) -> Path:
    """A scene file path (relative to the current folder or the checkout), or a scene NAME
    looked up in ``./scenes``, the checkout's ``scenes/`` and the installed data folder
    (:mod:`flexbody.cli.shipped`); the refusal says where it looked."""
    from flexbody.core.errors import SceneError

    from .shipped import CHECKOUT, scene_folders

    path = Path(name)
    if path.is_file():
        return path
    if not path.is_absolute() and (CHECKOUT / path).is_file():  # e.g. in the Docker image
        return CHECKOUT / path
    folders = scene_folders()
    for folder in folders:
        candidate = folder / f"{name}.toml"
        if candidate.is_file():
            return candidate
    known = sorted({p.stem for folder in folders if folder.is_dir() for p in folder.glob("*.toml")})
    looked = ", ".join(str(folder) for folder in folders)
    raise SceneError(
        f"no scene file {str(name)!r}, nor a scene of that name (looked in {looked}); fix: "
        "give a scene file path" + (f" or one of the names {', '.join(known)}" if known else "")
    )


def load_named_scene(name: str | Path):
    """:func:`resolve_scene`, read, with an installed scene's model sent to ``./out``
    (:func:`flexbody.cli.shipped.redirect_installed_model`)."""
    from flexbody.dynamics.scene_file import load_scene_file

    from .shipped import redirect_installed_model

    return redirect_installed_model(load_scene_file(resolve_scene(name)))


def default_output(scene) -> Path:
    """Where results go without ``-o``: ``./<scene file stem>`` in the current folder."""
    return Path.cwd() / scene.path.stem


def lacks_point_matrices(scene, model) -> bool:
    """True when a scene point has no second-order matrices or no stress shapes in
    ``model`` (kind ``none`` counts: the build said why it has none)."""
    from flexbody.dynamics.scene import nearest_node

    if not scene.points:
        return False
    have = set(model.second_order_nodes.tolist()) & set(model.stress_nodes.tolist())
    return any(nearest_node(model.nodes, p.position)[0] not in have for p in scene.points)


def stale_by_file_times(scene, geometry: Path | None) -> list[Path]:
    """Inputs newer than the scene's model: the rule for a schema-1 model, which has no
    build record (all inputs when the model is missing)."""
    inputs = [p for p in (scene.spec_path, geometry) if p is not None]
    if scene.fidelity == "auto":
        inputs.append(scene.path)  # the automatic choice depends on the scene too
    if not scene.model_path.exists():
        return inputs
    built = scene.model_path.stat().st_mtime
    return [p for p in inputs if p.exists() and p.stat().st_mtime > built]


def spec_inputs(spec_path: Path) -> list[Path]:
    """The files a build of the spec at ``spec_path`` reads besides the spec: its geometry
    source, or for a spec naming a NASTRAN deck, the deck and its INCLUDE files."""
    from flexbody.preprocess.nastran.deck_spec import is_deck_spec

    if is_deck_spec(spec_path):
        from flexbody.preprocess.nastran.cards import scan_deck
        from flexbody.preprocess.nastran.deck_spec import load_deck_spec

        return list(scan_deck(load_deck_spec(spec_path).deck).files)
    from flexbody.preprocess.pipeline import spec_input_files
    from flexbody.preprocess.spec import load_spec

    return spec_input_files(load_spec(spec_path))


def build_reasons(scene, inputs: list[Path]) -> list[str]:
    """Why the scene's model must be built from its spec now; empty when it is up to date.

    Parameters
    ----------
    scene : SceneFile
        The scene (its model path, fidelity, output points, motion table).
    inputs : list of Path
        The files its ``[scene] spec`` reads (:func:`spec_inputs`).

    Returns
    -------
    list of str
        One phrase per reason (``"it does not exist"``, ``"meshes/x.toml changed"``, ...).
    """
    from flexbody.core.build_record import scene_digest, stale_reasons
    from flexbody.core.errors import FlexbodyError
    from flexbody.core.model import read_model

    if not scene.model_path.exists():
        return ["it does not exist"]
    try:
        model = read_model(scene.model_path)  # read once: its record and its point matrices
    except FlexbodyError as exc:
        return [f"it cannot be read ({exc})"]
    record = model.build
    if not record.recorded:
        print(
            f"note: model {scene.model_path} has no build record (schema 1): its staleness "
            "is judged by file times; a rebuild records its inputs by content",
            file=sys.stderr,
        )
        stale = stale_by_file_times(scene, inputs[0] if inputs else None)
        reasons = [f"{p} is newer" for p in stale]
    else:
        auto = scene.fidelity == "auto"
        reasons = stale_reasons(
            record,
            scene.spec_path,
            inputs,
            scene_hash=scene_digest(scene.path, scene.motion_file) if auto else None,
        )
        if not auto and record.fidelity == "auto":
            reasons.append('it was chosen by fidelity = "auto"; the scene asks for the spec')
    if not reasons and lacks_point_matrices(scene, model):
        reasons.append(
            "it lacks second-order matrices or stress shapes for the scene's output points"
        )
    return reasons


def warn_stale_model(scene, used_by: str) -> None:
    """Warn when a model is used as it is although its spec would rebuild it.

    ``flexbody run --no-rebuild`` and ``flexbody sweep`` never build; they judge the
    model by the same comparison as a run that builds (:func:`build_reasons`: the
    spec's and its geometry's digests in the model's build record, the flexbody
    version) and warn — the choice is deliberate, so they do not refuse.  For a
    ``[[bodies]]`` scene each body's model with a spec is judged.

    Parameters
    ----------
    scene : SceneFile
    used_by : str
        What uses the model as it is (``"--no-rebuild"``, ``"flexbody sweep"``).
    """
    from flexbody.core.errors import FlexbodyError

    views = [body_scene(scene, b) for b in scene.bodies] if scene.has_bodies else [scene]
    for view in views:
        if view.spec_path is None or not view.model_path.is_file():
            continue
        if not Path(view.spec_path).is_file():
            continue  # the missing spec is the build's to report
        try:
            reasons = build_reasons(view, spec_inputs(view.spec_path))
        except (FlexbodyError, ImportError, OSError, ValueError):
            # no preprocess here (a simulate-only install) or a spec it cannot read: the
            # spec's own digest against the one recorded (its geometry is not judged)
            from flexbody.core.build_record import file_digest
            from flexbody.core.model import read_model

            try:
                record = read_model(view.model_path).build
            except FlexbodyError:
                continue  # the run itself says what is wrong with the model
            changed = record.recorded and record.spec_hash != file_digest(view.spec_path)
            reasons = [f"{view.spec_path} changed"] if changed else []
        if not reasons:
            continue
        warnings.warn(
            f"model {view.model_path} is stale against its spec {view.spec_path} "
            f"({'; '.join(reasons)}); {used_by} uses it as it is; fix: `flexbody run "
            f"{scene.path}` without --no-rebuild rebuilds it (or `flexbody build "
            f"{view.spec_path} -o {view.model_path}`)",
            stacklevel=2,
        )


def run_pipeline(
    scene_name: str | Path,
    output: str | Path | None = None,
    *,
    rebuild: bool = False,
    build: bool = True,
    dt: float | None = None,
    force: bool = False,
    paraview_frames: int | None = None,
    plots: bool = True,
    animate: bool = False,
) -> int:
    """Build if stale (auto fidelity where the scene asks), simulate, plot; exit code.

    Parameters
    ----------
    scene_name : path or str
        Scene file, or the name of one in ``scenes/``.
    output : path, optional
        Results folder; default :func:`default_output`.
    rebuild : bool
        Rebuild the model even when it is up to date.
    build : bool
        False (``--no-rebuild``): never build; simulate the model file as it is.
    dt, force
        As ``flexbody run --dt/--force`` (validated like ``[integrator] dt``).
    paraview_frames : int, optional
        Also write the ParaView output with this many frames (``--paraview``).
    plots : bool
        Write the PNG plots (``--no-plots``: not).
    animate : bool
        Also write the animation (``--animate``).
    """
    from flexbody.core.atomic import check_output_folder, temporary_path
    from flexbody.core.errors import SceneError

    scene = load_named_scene(scene_name)
    if scene.has_bodies:  # several bodies on one hub: each body's model built on its own
        return _run_bodies(
            scene,
            output,
            rebuild=rebuild,
            build=build,
            dt=dt,
            force=force,
            paraview_frames=paraview_frames,
            plots=plots,
            animate=animate,
        )
    if scene.spec_path is None and rebuild:
        raise SceneError(
            f"--rebuild: scene file {scene.path} has no [scene] spec to build its model from; "
            'fix: add spec = "SPEC.toml" to [scene], or drop --rebuild'
        )
    if scene.spec_path is None and scene.fidelity == "auto" and build:
        raise SceneError(
            f'scene file {scene.path}: fidelity = "auto" chooses the model from [scene] spec, '
            'which is missing; fix: add spec = "SPEC.toml", or set fidelity = "manual" to run '
            "the model file as it is"
        )
    output = Path(output) if output is not None else default_output(scene)
    inputs = [scene.path, scene.model_path, scene.motion_file, scene.spec_path, *scene.input_files]
    names = RESULT_FILES + (PARAVIEW_FILES if paraview_frames is not None else ())
    names += (ANIMATION_FILE,) if animate else ()
    check_output_folder(output, inputs=inputs, names=names)
    if build and scene.spec_path is not None:  # preprocess only where there is something to build
        from .build import auto_build_command, build_command

        reasons = build_reasons(scene, spec_inputs(scene.spec_path))
        if rebuild or reasons:
            why = "; ".join(reasons) if reasons else "--rebuild"
            print(f"building model {scene.model_path} ({why})", file=sys.stderr)
            # built beside the model and put in its place only once the scene runs on it:
            # a refusal (an output point off the new body, a step that does not resolve it)
            # leaves the previous model as it was
            scene.model_path.parent.mkdir(parents=True, exist_ok=True)
            candidate = temporary_path(scene.model_path)
            try:
                if scene.fidelity == "auto":
                    auto_build_command(scene.path, candidate, shown_as=scene.model_path)
                else:
                    status = build_command(
                        scene.spec_path,
                        candidate,
                        output_points=scene.path,
                        shown_as=scene.model_path,
                    )
                    if status:
                        return status
                _check_scene_binds(scene, candidate, dt, force)
                os.replace(candidate, scene.model_path)
                print(f"wrote {scene.model_path}", file=sys.stderr)
            except ModuleNotFoundError as exc:
                raise _cannot_build(scene, why, exc) from None
            finally:
                if candidate.exists():
                    candidate.unlink()
        else:
            print(
                f"model {scene.model_path} is up to date (use --rebuild to force)",
                file=sys.stderr,
            )
    if not build:
        warn_stale_model(scene, "--no-rebuild")
    # the time step: --dt, else [integrator] dt, else the one rule of
    # flexbody.dynamics.step_limit.choose_time_step (with the scene's tolerance where
    # fidelity = "auto": the step auto recorded in the model's build record)
    return simulate_scene(
        scene.path,
        output,
        dt=dt,
        force=force,
        paraview_frames=paraview_frames,
        plots=plots,
        animate=animate,
    )


def body_scene(scene, body):
    """A one-body view of a ``[[bodies]]`` entry for the staleness rules of
    :func:`build_reasons`: its model, spec and points (in its own frame)."""
    import dataclasses

    return dataclasses.replace(
        scene,
        model_path=body.model_path,
        spec_path=body.spec_path,
        points=body.points,
        fidelity="manual",
        bodies=(),
    )


def _build_body(body, candidate: Path) -> None:
    """Build one body's model from its spec into ``candidate``, with second-order
    matrices and stress shapes for its output points and all 21 load sets (the hub's
    motion reaches the body through its frame: any set may be excited)."""
    import numpy as np

    from flexbody.preprocess.nastran.deck_spec import is_deck_spec

    positions = np.array([p.position for p in body.points], dtype=float).reshape(-1, 3)
    positions = np.unique(positions, axis=0)  # bodies sharing a model ask for one tip each
    points = positions if positions.size else None
    if is_deck_spec(body.spec_path):
        from .build import _build_deck

        report = _build_deck(body.spec_path, candidate, False, None, "", points, {})
    else:
        from flexbody.preprocess.family import require_family
        from flexbody.preprocess.pipeline import build_model
        from flexbody.preprocess.spec import load_spec

        spec = load_spec(body.spec_path)
        require_family(spec)
        report = build_model(spec, candidate, output_points=points)
    from flexbody.preprocess.report import summary_table

    report.output = None  # said once it is in place
    print(summary_table(report))


def _run_bodies(
    scene,
    output,
    *,
    rebuild: bool,
    build: bool,
    dt,
    force: bool,
    paraview_frames,
    plots: bool,
    animate: bool,
) -> int:
    """:func:`run_pipeline` for a ``[[bodies]]`` scene: build every stale body's model
    from its spec (each model file judged and built on its own, with the points of every
    body it serves; all replaced only once the whole scene binds to them), then simulate
    the union."""
    import dataclasses

    from flexbody.core.atomic import check_output_folder, temporary_path
    from flexbody.core.errors import FlexbodyError, SceneError
    from flexbody.dynamics.scene import bind_scene
    from flexbody.dynamics.scene_file import override_integrator

    with_spec = [b for b in scene.bodies if b.spec_path is not None]
    if rebuild and not with_spec:
        raise SceneError(
            f"--rebuild: scene file {scene.path} has no [[bodies]] spec to build a model from; "
            'fix: add spec = "SPEC.toml" to the [[bodies]] entries, or drop --rebuild'
        )
    output = Path(output) if output is not None else default_output(scene)
    inputs = [scene.path, scene.motion_file, *scene.input_files]
    inputs += [p for b in scene.bodies for p in (b.model_path, b.spec_path)]
    names = RESULT_FILES + (PARAVIEW_FILES if paraview_frames is not None else ())
    names += (ANIMATION_FILE,) if animate else ()
    check_output_folder(output, inputs=inputs, names=names)
    shared: dict[Path, list] = {}  # one model file may serve several bodies (a rotor's blades)
    for body in with_spec:
        shared.setdefault(body.model_path, []).append(body)
    for model_path, group in shared.items():
        specs = {b.spec_path for b in group}
        if len(specs) > 1:
            raise SceneError(
                f"scene file {scene.path}: {group[0].where} and {group[1].where} name one model "
                f"file {model_path} but different specs ({', '.join(map(str, sorted(specs)))}); "
                "fix: give each spec its own model file, or one spec to both"
            )
    if not build:
        warn_stale_model(scene, "--no-rebuild")
    candidates: dict[Path, Path] = {}  # model file -> its freshly built candidate
    try:
        for model_path, group in shared.items() if build else ():
            points = tuple(p for b in group for p in b.points)  # all in the body's own frame
            first = dataclasses.replace(group[0], points=points)
            names = ", ".join(b.where for b in group)
            reasons = build_reasons(body_scene(scene, first), spec_inputs(first.spec_path))
            if not (rebuild or reasons):
                print(
                    f"{names}: model {model_path} is up to date (use --rebuild to force)",
                    file=sys.stderr,
                )
                continue
            why = "; ".join(reasons) if reasons else "--rebuild"
            print(f"{names}: building model {model_path} ({why})", file=sys.stderr)
            model_path.parent.mkdir(parents=True, exist_ok=True)
            candidates[model_path] = temporary_path(model_path)
            try:
                _build_body(first, candidates[model_path])
            except ModuleNotFoundError as exc:
                raise _cannot_build(body_scene(scene, first), why, exc) from None
        if candidates:  # the scene must run on the new models before any replaces its file
            trial = dataclasses.replace(
                override_integrator(scene, dt=dt),
                bodies=tuple(
                    dataclasses.replace(b, model_path=candidates.get(b.model_path, b.model_path))
                    for b in scene.bodies
                ),
            )
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the run itself says what it has to say
                try:
                    bind_scene(trial, force=force)
                except FlexbodyError as exc:
                    raise SceneError(
                        f"{exc} (the models just built, {', '.join(map(str, candidates))}, do "
                        "not run this scene: the previous models are kept)"
                    ) from exc
            for model_path, candidate in candidates.items():
                os.replace(candidate, model_path)
                print(f"wrote {model_path}", file=sys.stderr)
    finally:
        for candidate in candidates.values():
            if candidate.exists():
                candidate.unlink()
    return simulate_scene(
        scene.path,
        output,
        dt=dt,
        force=force,
        paraview_frames=paraview_frames,
        plots=plots,
        animate=animate,
    )


def _check_scene_binds(scene, model_path: Path, dt: float | None, force: bool) -> None:
    """Bind ``scene`` to the model at ``model_path`` as the run will (output points on the
    body, load sets, time step): raises the run's own refusal before anything is replaced."""
    import dataclasses

    from flexbody.core.errors import FlexbodyError, SceneError
    from flexbody.dynamics.scene import bind_scene
    from flexbody.dynamics.scene_file import override_integrator

    candidate = dataclasses.replace(override_integrator(scene, dt=dt), model_path=model_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the run itself says what it has to say
        try:
            bind_scene(candidate, force=force)
        except FlexbodyError as exc:
            kept = "the previous model is kept" if scene.model_path.exists() else "none kept"
            why = f"the model just built does not run this scene: {kept}"
            raise SceneError(f"{exc} ({why})") from exc


def _cannot_build(scene, why: str, exc: ModuleNotFoundError) -> Exception:
    """The one-line refusal when the model must be built and a module to build it is
    missing: what to install, and ``--no-rebuild`` where there is a model to run as it is."""
    from flexbody.core.errors import InputError

    from .common import missing_module_hint

    hint = missing_module_hint(exc.name)
    if hint is None:
        return exc
    rerun = (
        f"; or simulate the existing {scene.model_path} as it is: `flexbody run "
        f"{scene.path} --no-rebuild`"
        if scene.model_path.exists()
        else ""
    )
    return InputError(f"model {scene.model_path} must be built ({why}) and {hint}{rerun}")


def simulate_scene(
    scene_path: Path,
    output: Path,
    *,
    dt=None,
    force: bool = False,
    paraview_frames: int | None = None,
    plots: bool = True,
    animate: bool = False,
) -> int:
    """Simulate a scene and write results and plots to ``output``; prints the summary.

    The output folder is checked before the model is read; ``dt`` overrides
    ``[integrator] dt`` under the same rules; ``force`` accepts a ``dt`` above the
    resolution limit (and says so); ``paraview_frames`` also writes the ParaView
    output with that many frames; ``plots=False`` writes no PNGs (and needs no
    matplotlib); ``animate`` also writes the animation
    (:mod:`flexbody.dynamics.animation`; Pillow is checked before the run).  Exit code
    0, or :data:`~flexbody.cli.common.EXIT_DIVERGED`.
    """
    from flexbody.core.atomic import check_output_folder
    from flexbody.dynamics.scene import bind_scene, check_run_size
    from flexbody.dynamics.scene_file import load_scene_file, override_integrator

    from .shipped import redirect_installed_model

    scene_file = override_integrator(
        redirect_installed_model(load_scene_file(scene_path), quiet=True),
        dt=dt,
    )
    inputs = [scene_file.path, scene_file.model_path, scene_file.motion_file, scene_file.spec_path]
    inputs += scene_file.input_files  # a free scene's load tables
    inputs += [p for b in scene_file.bodies for p in (b.model_path, b.spec_path)]
    names = RESULT_FILES + (PARAVIEW_FILES if paraview_frames is not None else ())
    names += (ANIMATION_FILE,) if animate else ()
    check_output_folder(output, inputs=inputs, names=names)
    if animate:
        from flexbody.dynamics.animation import require_gif_writer

        require_gif_writer()
    scene = bind_scene(scene_file, force=force)
    check_run_size(scene)  # steps and stored outputs within memory, before any integration
    if scene.time_step_note:
        print(f"warning: {scene.time_step_note} (--force)", file=sys.stderr)
    # Imported only now so that `--help`, `inspect` and scene errors need
    # neither the engine nor matplotlib (imported only when plotting).
    from flexbody.dynamics.report import format_run_summary
    from flexbody.dynamics.results import run_scene, write_results
    from flexbody.dynamics.validity import primary_divergence_message, quiet_divergence

    run = run_scene(scene)
    files = quiet_divergence(write_results)(output, run, paraview_frames=paraview_frames)
    if paraview_frames is not None:  # what the ParaView files hold: frames, cells, size
        from flexbody.dynamics.interop.paraview import paraview_summary

        print(paraview_summary(files["body.xdmf"], files["body.h5"]), file=sys.stderr)
    if plots:
        from flexbody.dynamics.plotting import write_plots

        # a diverged history is a verdict in the summary, not numpy warnings from the plots
        files.update(quiet_divergence(write_plots)(output, run))
        from flexbody.dynamics.stress_plot import write_stress_plots

        files.update(quiet_divergence(write_stress_plots)(output, run))
        if scene.is_free:  # and the state of B (flexbody/dynamics/free_plotting.py)
            from flexbody.dynamics.free_plotting import write_free_plots

            files.update(quiet_divergence(write_free_plots)(output, run))
    if animate:
        from flexbody.dynamics.animation import write_animation

        files.update(quiet_divergence(write_animation)(output, run))
    print(quiet_divergence(format_run_summary)(run, files))
    message = None if run.verdicts is None else primary_divergence_message(run.verdicts)
    if message is not None:
        print(f"{PROG}: error: {message}", file=sys.stderr)
        return EXIT_DIVERGED
    return 0
