"""Command line: ``python -m preprocess SPEC.toml -o MODEL.h5``, ``... inspect FILE``,
``... mesh-check SPEC.toml`` and ``... reference SCENE.toml -o DIR``."""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

from dynamics.errors import FlexbodyError

__all__ = ["main"]

_SUBCOMMANDS = ("build", "inspect", "reference", "mesh-check", "mesh-convergence")


def _build(args: argparse.Namespace) -> int:
    from .pipeline import build_model
    from .report import summary_table
    from .spec import load_spec

    spec = load_spec(args.spec)
    output = args.output or f"{spec.name}.h5"
    print(f"preprocess {args.spec} -> {output}", file=sys.stderr)
    load_sets, reason = None, ""
    if args.scene:
        from dynamics.model import LOAD_SET_NAMES
        from dynamics.pruning import active_load_sets
        from dynamics.scene import load_scene_motion

        motion, duration = load_scene_motion(args.scene)
        load_sets = active_load_sets(motion, duration)
        names = [LOAD_SET_NAMES[k] for k in range(12) if load_sets[k]]
        reason = f"A_k = 0 throughout scene {args.scene}"
        print(
            f"scene {args.scene} excites force sets {', '.join(names) or 'none'}", file=sys.stderr
        )
    points_scene = args.output_points or args.scene
    output_points = None
    if points_scene:
        from dynamics.scene import load_scene_point_positions

        output_points = load_scene_point_positions(points_scene)
        print(
            f"second-order matrices for the {len(output_points)} output points of {points_scene}",
            file=sys.stderr,
        )
    report = build_model(
        spec,
        output,
        quiet=args.quiet,
        load_sets=load_sets,
        load_set_reason=reason,
        output_points=output_points,
    )
    print(summary_table(report))
    return 0


def _inspect(args: argparse.Namespace) -> int:
    from .inspect_geometry import format_entities, inspect_geometry

    print(format_entities(inspect_geometry(args.file)))
    return 0


def _mesh_check(args: argparse.Namespace) -> int:
    from dynamics.errors import InputError

    from .mesh_study import choose_mesh, resizable
    from .spec import load_spec, parameter_values

    if not 0 < args.tolerance < 1:
        raise InputError(f"--tolerance {args.tolerance}: use a fraction in (0, 1), e.g. 0.03")
    spec = load_spec(args.spec)
    if not resizable(spec):
        raise InputError(
            f"{args.spec}: [mesh] says neither how fine to mesh (size, or elements_per_feature "
            "for solids) nor which geometry parameters count elements or set their size "
            "(density_parameters, size_parameters), so there is nothing to scale; add e.g. "
            'size = 0.01 or density_parameters = ["n_length"]'
        )
    cutoff = _checked_cutoff(args)
    choice = choose_mesh(spec, cutoff, args.tolerance)
    for line in choice.reasons:
        print(line)
    if choice.coefficient is None:
        return 0
    mesh = choice.mesh
    if mesh.density_parameters or mesh.size_parameters:
        suggestion = f"[geometry] parameters: {parameter_values(mesh)}"
    else:
        suggestion = f"[mesh] size = {mesh.size:.4g}" if mesh.size else "the spec's [mesh]"
    if mesh.surface_algorithm != spec.mesh.surface_algorithm:
        suggestion += f' and [mesh] surface_algorithm = "{mesh.surface_algorithm}"'
    verdict = "keep the spec's mesh" if not choice.changed else f"suggested: {suggestion}"
    if not choice.reliable:
        verdict = (
            f"suggested, but the estimate is unreliable (see above): {suggestion}"
            if choice.changed
            else "no mesh suggested: the estimate is unreliable (see above)"
        )
    elif not choice.adequate:
        verdict = f"finest mesh tried, still short of the criterion: {suggestion}"
    print(f"{verdict} (tolerance {args.tolerance:g} on the response)")
    return 0


def _mesh_convergence(args: argparse.Namespace) -> int:
    from .mesh_study import convergence_table
    from .spec import load_spec

    spec = load_spec(args.spec)
    cutoff = _checked_cutoff(args)
    levels = convergence_table(spec, args.scales, cutoff)
    print("| scale | mesh | cells | ω [rad/time] | change from previous |")
    print("|---|---|---|---|---|")
    previous = None
    for level in levels:
        if level.omega is None:
            print(f"| {level.scale:g} | not made (see below) | — | — | — |")
            continue
        k = level.omega.size if previous is None else min(level.omega.size, previous.size)
        change = (
            "—"
            if previous is None
            else ", ".join(
                f"{(a - b) / b:+.2%}" for a, b in zip(level.omega[:k], previous[:k], strict=True)
            )
        )
        omega = ", ".join(f"{w:.6g}" for w in level.omega)
        print(f"| {level.scale:g} | {level.describe()} | {level.n_cells} | {omega} | {change} |")
        previous = level.omega
    for level in levels:
        if level.note:
            print(f"scale {level.scale:g}: {level.note}")
    return 1 if any(level.omega is None for level in levels) else 0


def _checked_cutoff(args: argparse.Namespace) -> float:
    """ω_c from --scene or --max-frequency-hz (0: the first mode only); prints why."""
    from dynamics.errors import InputError

    if args.scene and args.max_frequency_hz is not None:
        raise InputError("give either --scene or --max-frequency-hz, not both")
    if args.scene:
        from dynamics.scene import load_scene_motion

        from .fidelity import mode_cutoff

        motion, duration = load_scene_motion(args.scene)
        cutoff, why = mode_cutoff(motion, duration)
        print(why)
        return cutoff
    if args.max_frequency_hz is not None:
        if not args.max_frequency_hz > 0:
            raise InputError(f"--max-frequency-hz {args.max_frequency_hz}: must be > 0")
        print(f"modes checked: those below {args.max_frequency_hz:g} Hz (at least the first)")
        return 2 * np.pi * args.max_frequency_hz
    print("modes checked: the first (give --scene or --max-frequency-hz for more)")
    return 0.0


def _reference(args: argparse.Namespace) -> int:
    from .reference_scene import load_reference_scene, run_reference_scene, write_reference

    scene = load_reference_scene(args.scene, dt=args.dt)
    print(
        f"full-order reference: {scene.name}, mesh of {scene.spec_path}, dt {scene.dt:g}, "
        f"{scene.duration:g} long",
        file=sys.stderr,
    )
    result = run_reference_scene(scene)
    files = write_reference(args.output, scene, result)
    for name in scene.points:
        peak = float(np.abs(result.displacements[name]).max())
        print(
            f"  {name}: node {result.node_indices[name]} at "
            f"{np.round(result.node_coordinates[name], 6).tolist()}, peak |u_i| {peak:.6g}"
        )
    info = result.info
    print(
        f"  {info.get('n_steps')} steps, {info.get('n_dofs')} DOFs, "
        f"{info.get('newton_iterations_total')} Newton iterations, "
        f"wall time {info.get('wall_time_s', float('nan')):.1f} s"
    )
    for path in files.values():
        print(f"  wrote {path}")
    return 0


def _add_cutoff_arguments(parser: argparse.ArgumentParser) -> None:
    """--scene / --max-frequency-hz: which modes a mesh command checks (see _checked_cutoff)."""
    parser.add_argument("--scene", help="check the modes this scene's motion needs (ω_c)")
    parser.add_argument("--max-frequency-hz", type=float, help="check the modes below this")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m preprocess",
        description="Build a flexbody model (modes + motion stiffness) from a geometry spec.",
        epilog="Usage: `python -m preprocess SPEC.toml -o MODEL.h5` (same as `build`), or "
        "`python -m preprocess inspect PART.step` to list faces for clamp selectors.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="run the pipeline for a spec and write the model file")
    b.add_argument("spec", help="spec TOML (see meshes/cantilever.toml)")
    b.add_argument("-o", "--output", help="model file to write (default: <name>.h5)")
    b.add_argument("-q", "--quiet", action="store_true", help="no progress display")
    b.add_argument(
        "--scene",
        help="compute only the load sets this scene's motion excites (others flagged pruned); "
        "its output points also get second-order (foreshortening) matrices",
    )
    b.add_argument(
        "--output-points",
        metavar="SCENE.toml",
        help="only give this scene's [[output.points]] second-order (foreshortening) matrices "
        "(all load sets are kept); without it or --scene the model has none",
    )
    b.set_defaults(handler=_build)
    i = sub.add_parser(
        "inspect", help="list a geometry's volumes and faces (CAD, .py, .geo, .msh or a spec)"
    )
    i.add_argument("file", help="STEP/IGES/BREP, .py/.geo script, .msh, or a spec .toml")
    i.set_defaults(handler=_inspect)
    m = sub.add_parser(
        "mesh-check",
        help="estimate the mesh's frequency error and suggest the coarsest adequate mesh",
        description="Solve the lowest modes on coarser probe meshes, estimate the relative "
        "frequency error of any mesh (Richardson) and name the coarsest mesh whose response "
        "error meets --tolerance (docs/mesh-adequacy.md). Nothing is built.",
    )
    m.add_argument(
        "spec",
        help="spec TOML with [mesh] size, elements_per_feature, density_parameters or "
        "size_parameters",
    )
    m.add_argument(
        "--tolerance", type=float, default=0.03, help="response tolerance (fraction, default 0.03)"
    )
    _add_cutoff_arguments(m)
    m.set_defaults(handler=_mesh_check)
    c = sub.add_parser(
        "mesh-convergence",
        help="solve the lowest modes on the spec's mesh scaled by each --scales value",
        description="The by-hand mesh convergence check: the spec's mesh family (as "
        "mesh-check scales it) at element size h / s for each s, and the modes below the "
        "cutoff on each. Nothing is built.",
    )
    c.add_argument("spec", help="spec TOML that mesh-check accepts")
    c.add_argument(
        "--scales",
        type=float,
        nargs="+",
        default=[0.5, 1.0, 2.0],
        help="refinement factors s (element size h / s; default 0.5 1 2)",
    )
    _add_cutoff_arguments(c)
    c.set_defaults(handler=_mesh_convergence)
    r = sub.add_parser(
        "reference", help="full-order geometrically nonlinear FE run of a scene (the truth)"
    )
    r.add_argument("scene", help="scene TOML with [scene] spec naming the mesh")
    r.add_argument("-o", "--output", required=True, help="output folder")
    r.add_argument("--dt", type=float, help="time step (default: the scene's [integrator] dt)")
    r.set_defaults(handler=_reference)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 on a user error, with a message)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in _SUBCOMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "build")
    args = _parser().parse_args(argv)
    warnings.filterwarnings("ignore", message="Module .* was already imported")
    try:
        return args.handler(args)
    except FlexbodyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
