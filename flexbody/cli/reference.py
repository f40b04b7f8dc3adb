"""``flexbody reference SCENE.toml -o OUTDIR [--dt DT]``: the full-order geometrically
nonlinear FE run of a scene, the truth the reduced model is checked against
(:mod:`flexbody.preprocess.reference`, docs/reference.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import keep_ctrl_c_in_python

__all__ = [
    "HELP",
    "NAME",
    "add_args",
    "check_reference_dt",
    "handle",
    "reference_command",
    "refuse_structural_spec",
]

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
    parser.add_argument(
        "--force",
        action="store_true",
        help="run a dt above the resolution limit of the scene's modes and motion anyway (says so)",
    )


def handle(args: argparse.Namespace) -> int:
    """Parsed arguments → :func:`reference_command`."""
    from .run import resolve_scene

    return reference_command(resolve_scene(args.scene), args.output, dt=args.dt, force=args.force)


def check_reference_dt(scene_path: str | Path, dt: float | None, force: bool = False) -> str:
    """Check the reference's time step against the run's resolution limit.

    The limit is the one a ``flexbody run`` of the scene applies
    (:func:`flexbody.dynamics.step_limit.time_step_limit`: 10 steps per period of the
    fastest kept vibration mode of the scene's model, of the peak spin and of a
    spin-up's rise time, generalized-α).  Without the model file only the motion is
    checked, and a note says so.

    Parameters
    ----------
    scene_path : path
        The scene file.
    dt : float or None
        ``--dt`` (None: the scene's ``[integrator] dt``).
    force : bool
        Accept a ``dt`` above the limit; the returned note says so.

    Returns
    -------
    str
        A note for stderr ("" when the step resolves the scene).

    Raises
    ------
    SceneError
        A ``--dt`` that is not a positive number (as ``[integrator] dt``), or one above
        the limit without ``force``.
    """
    import math

    from flexbody.core.errors import SceneError
    from flexbody.dynamics.scene_file import load_scene_file, override_integrator
    from flexbody.dynamics.step_limit import (
        MIN_STEPS_PER_PERIOD,
        peak_spin_rate,
        period_error,
        time_step_limit,
    )

    scene = override_integrator(load_scene_file(scene_path), dt=dt)
    step = scene.integrator.dt
    if step is None or scene.is_free or scene.has_bodies:
        return ""  # the reference's own refusals say why
    where = "--dt" if dt is not None else "[integrator] dt"
    note = ""
    rho = scene.integrator.rho_inf
    if scene.model_path.is_file():
        from flexbody.dynamics.scene import _read_bound_model, _truncate

        model = _truncate(scene, _read_bound_model(scene))  # as the run keeps it
        limit, why = time_step_limit(model, scene.motion, scene.duration, "generalized-alpha", rho)
    else:
        note = (
            f"note: model {scene.model_path} does not exist: {where} = {step:g} is checked "
            "against the motion only, not against the body's modes (build the model to check "
            "both)"
        )
        rate = peak_spin_rate(scene.motion, scene.duration)
        candidates = [(rate, f"the peak spin rate |ω| = {rate:.4g}")] if rate > 0 else []
        rise = getattr(scene.motion, "rise_time", None)
        if rise:
            candidates.append((2 * math.pi / rise, f"the spin-up's rise time T = {rise:g}"))
        if not candidates:
            return note
        fastest, what = max(candidates)
        limit = 2 * math.pi / fastest / MIN_STEPS_PER_PERIOD
        why = f"{what}: {MIN_STEPS_PER_PERIOD} steps per period {2 * math.pi / fastest:.4g}"
    if limit is None or step <= limit:
        return note
    per_period = MIN_STEPS_PER_PERIOD * limit / step
    error = period_error(2 * math.pi / per_period, rho)
    problem = (
        f"{where} = {step:g} is above the resolution limit {limit:.4g} of {why}; it is "
        f"{per_period:.3g} steps per that period (period error {error:.1%}): the 'truth' "
        "would not resolve the motion it is the truth of"
    )
    if force:
        return (note + "\n" if note else "") + f"warning: time step forced: {problem} (--force)"
    raise SceneError(
        f"scene file {scene.path}: {problem}; fix: use --dt ≤ {limit:.4g} (the limit "
        "flexbody run applies to this scene), or pass --force to run anyway"
    )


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
    scene_path: str | Path,
    output: str | Path,
    *,
    dt: float | None = None,
    force: bool = False,
) -> int:
    """The full-order nonlinear FE run of a scene into the folder ``output``; exit code.

    ``dt`` (``--dt``) is checked first against the run's resolution limit
    (:func:`check_reference_dt`; ``force`` runs it anyway, with a warning).
    """
    keep_ctrl_c_in_python()
    import numpy as np

    from flexbody.core.atomic import check_output_folder
    from flexbody.preprocess.reference.scene import (
        load_reference_scene,
        run_reference_scene,
        write_reference,
    )
    from flexbody.preprocess.spec import load_spec

    note = check_reference_dt(scene_path, dt, force)
    scene = load_reference_scene(scene_path, dt=dt)
    refuse_structural_spec(load_spec(scene.spec_path))
    if note:
        print(note, file=sys.stderr)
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
