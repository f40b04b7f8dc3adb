"""``flexbody reference SCENE.toml -o OUTDIR [--dt DT]``: the full-order geometrically
nonlinear FE run of a scene, the truth the reduced model is checked against
(:mod:`flexbody.preprocess.reference`, docs/reference.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import keep_ctrl_c_in_python

__all__ = ["HELP", "NAME", "add_args", "handle", "reference_command", "refuse_structural_spec"]

NAME = "reference"
HELP = "full-order nonlinear FE run of a scene (the truth)"


def add_args(parser: argparse.ArgumentParser) -> None:
    """``SCENE -o OUTDIR [--dt DT]``."""
    parser.add_argument(
        "scene",
        metavar="SCENE",
        help="scene file with [scene] spec naming the mesh, or a name in scenes/",
    )
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR")
    parser.add_argument("--dt", type=float, help="time step (default: the scene's [integrator] dt)")


def handle(args: argparse.Namespace) -> int:
    """Parsed arguments → :func:`reference_command`."""
    from .run import resolve_scene

    return reference_command(resolve_scene(args.scene), args.output, dt=args.dt)


def refuse_structural_spec(spec) -> None:
    """Refuse a spec with ``[groups]`` tables: the full-order reference is solids only.

    ``flexbody reference`` runs the total-Lagrangian solid FE of
    :mod:`flexbody.preprocess.reference` on the spec's closed volumes; beams, shells,
    membranes and lumped masses (alone, or coupled to a solid through ``[couplings]``)
    have no full-order counterpart there (docs/reference.md, "Limits and what is left").

    Parameters
    ----------
    spec : flexbody.preprocess.spec.PreprocessSpec
        The scene's ``[scene] spec``, loaded.

    Raises
    ------
    InputError
        The spec has ``[groups]`` tables; the message names them, their families, what
        the command supports and what to do instead.
    """
    from flexbody.core.errors import InputError

    groups = getattr(spec, "groups", None) or {}
    if not groups:
        return
    named = ", ".join(
        f"{name} ({table.get('family', '?') if isinstance(table, dict) else '?'})"
        for name, table in groups.items()
    )
    mixed = " coupled to a solid by [couplings]" if getattr(spec, "couplings", None) else ""
    raise InputError(
        f"{spec.spec_path}: [groups] {named}{mixed}: `flexbody reference` runs the full-order "
        "nonlinear FE of solid bodies only (a spec of closed volumes with [materials] and no "
        "[groups]); beams, shells, membranes and lumped masses have no full-order "
        "counterpart in it (docs/reference.md, 'Limits'); fix: give the scene a solid spec "
        "of the part, or check this model with `flexbody run` against its closed forms "
        "(the planar beam's nonlinear check is the co-rotational test model of docs/fig6.md, "
        "not this command)"
    )


def reference_command(
    scene_path: str | Path, output: str | Path, *, dt: float | None = None
) -> int:
    """The full-order nonlinear FE run of a scene into the folder ``output``; exit code."""
    keep_ctrl_c_in_python()
    import numpy as np

    from flexbody.core.atomic import check_output_folder
    from flexbody.preprocess.reference.scene import (
        load_reference_scene,
        run_reference_scene,
        write_reference,
    )
    from flexbody.preprocess.spec import load_spec

    scene = load_reference_scene(scene_path, dt=dt)
    refuse_structural_spec(load_spec(scene.spec_path))
    check_output_folder(
        output, inputs=[scene.path, scene.spec_path], names=("results.h5", "results.csv")
    )
    print(
        f"full-order reference: {scene.name}, mesh of {scene.spec_path}, dt {scene.dt:g}, "
        f"{scene.duration:g} long",
        file=sys.stderr,
    )
    result = run_reference_scene(scene)
    files = write_reference(output, scene, result)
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
