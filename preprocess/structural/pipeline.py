"""Structural pipeline: beams, shells/membranes and lumped masses in one model.

:func:`build_structural_model` is the counterpart of
:func:`preprocess.pipeline.build_model` for specs with ``[groups.<name>]``
tables.  Stages: mesh (gmsh points/lines/triangles/quads by physical group) →
element blocks per family → sparse K, M → ONE SuperLU factorization of K →
modes (ARPACK shift-invert on that factorization) → 21 unit load sets and their
static solves (same factorization) → ``S⁽ᵏ⁾`` → invariants → model file.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from dynamics.errors import InputError
from dynamics.model import (
    N_LOAD_SETS,
    STATUS_COMPUTED,
    FlexibleBodyModel,
    Units,
    write_model,
)

from ..pipeline import PipelineReport
from ..progress import StageTimer
from ..second_order import second_order_point_matrices
from ..spec import ClampSelector, PreprocessSpec
from . import assembly, beam, geometric_stiffness, invariants, loads, mass, modes, shell
from .elements import DOFS_PER_NODE, ElementBlock
from .mesh import StructuralMesh, read_structural_mesh
from .spec import (
    BeamGroup,
    MassGroup,
    ShellGroup,
    StructuralGroup,
    parse_groups,
    parse_load_set_count,
)

__all__ = [
    "STATUS_COUPLES_NEGLECTED",
    "uses_structural_families",
    "build_structural_model",
    "build_from_mesh",
    "element_blocks",
    "clamped_nodes",
    "count_cells",
    "frequency_solver",
]

#: Status of the 9 couple sets when ``[load_sets] count = 12`` (paper Eq. 42).
STATUS_COUPLES_NEGLECTED = "not computed (rotatory inertia neglected: [load_sets] count = 12)"

_KIND_OF_FAMILY = {
    "beam": ("line",),
    "shell": ("triangle", "quad"),
    "membrane": ("triangle", "quad"),
    "mass": ("point",),
}
_DIM_OF_FAMILY = {"beam": 1, "shell": 2, "membrane": 2, "mass": 0}


def uses_structural_families(spec: PreprocessSpec) -> bool:
    """True when the spec has ``[groups]`` tables (build with this pipeline)."""
    return bool(getattr(spec, "groups", None))


def clamped_nodes(mesh: StructuralMesh, clamp: ClampSelector) -> np.ndarray:
    """Nodes of the clamp: a physical group (any dimension) or a node selector.

    Raises
    ------
    InputError
        No such group and no selector, a selector matching nothing, or the
        ``surfaces`` selector (CAD faces mean nothing for beams).
    """
    group = mesh.groups.get(clamp.group)
    if group is not None and group.cells:
        return group.node_indices()
    x = mesh.nodes
    tol = clamp.tolerance
    if clamp.plane is not None:
        normal, point = clamp.plane
        chosen = np.flatnonzero(np.abs((x - point) @ normal) <= tol)
    elif clamp.box is not None:
        lo, hi = np.asarray(clamp.box[:3]), np.asarray(clamp.box[3:])
        chosen = np.flatnonzero(np.all((x >= lo - tol) & (x <= hi + tol), axis=1))
    elif clamp.nearest is not None:
        chosen = np.array([int(np.argmin(np.linalg.norm(x - clamp.nearest, axis=1)))])
    elif clamp.surfaces is not None:
        raise InputError(
            "[clamp] surfaces = [...] selects CAD faces of solids; for a structural model name "
            "the clamped points/edges as a physical group or use plane, box or nearest"
        )
    else:
        have = sorted(n for n, g in mesh.groups.items() if g.cells)
        raise InputError(
            f"{mesh.source}: no physical group named {clamp.group!r} (the clamp); groups present: "
            f"{have}. Name the clamped points or edges, or give plane, box or nearest in [clamp]"
        )
    if chosen.size == 0:
        raise InputError(f"clamp selector {clamp.describe()} matches no node of the structure")
    return chosen


def _check_groups(mesh: StructuralMesh, groups: dict[str, StructuralGroup], clamp: str) -> None:
    solids = sorted(n for n, g in mesh.groups.items() if g.dim == 3)
    if solids:
        raise InputError(
            f"{mesh.source}: solid (3-D) groups {solids} are mixed with the structural groups "
            f"{sorted(groups)}; coupling solid translations to beam/shell rotations is not "
            "supported: model the body with one kind (solids through [materials] only, or "
            "beams/shells/masses through [groups])"
        )
    for name, group in groups.items():
        if name not in mesh.groups:
            have = sorted(n for n in mesh.groups if n != clamp)
            raise InputError(
                f"[groups.{name}]: the mesh has no physical group {name!r}; physical groups: {have}"
            )
        cells = mesh.groups[name]
        want = _DIM_OF_FAMILY[group.family]
        if cells.dim != want:
            kinds = sorted(cells.cells) or ["no cells"]
            raise InputError(
                f"[groups.{name}] family = {group.family!r} needs {want}-D cells, but physical "
                f"group {name!r} is {cells.dim}-D ({', '.join(kinds)})"
            )
        if cells.n_cells == 0:
            raise InputError(f"physical group {name!r} has no mesh cells")
    for name, cells in mesh.groups.items():
        if name in groups or name == clamp or cells.dim == 0:
            continue
        if cells.dim == 2 and not any(g.dim == 2 for n, g in mesh.groups.items() if n in groups):
            raise InputError(
                f"physical group {name!r} holds 2-D cells but has no [groups.{name}] table: a "
                'surface mesh is not a solid; give it family = "shell" or "membrane" with a '
                "thickness"
            )


def element_blocks(mesh: StructuralMesh, groups: dict[str, StructuralGroup]) -> list[ElementBlock]:
    """One :class:`ElementBlock` per group (beams, shells/membranes, masses)."""
    blocks = []
    for name, group in groups.items():
        cells = mesh.groups[name].cells
        if isinstance(group, BeamGroup):
            blocks.append(beam.beam_block(group, mesh.nodes, cells["line"]))
        elif isinstance(group, ShellGroup):
            tris = shell.triangulate(cells.get("triangle"), cells.get("quad"), mesh.nodes)
            blocks.append(shell.shell_block(group, mesh.nodes, tris))
        elif isinstance(group, MassGroup):
            blocks.append(mass.mass_block(group, mesh.nodes, cells["point"]))
    return blocks


def count_cells(mesh: StructuralMesh, groups: dict[str, StructuralGroup], clamp: str) -> int:
    """Beam and shell cells as :func:`build_from_mesh` counts them (quads = 2 triangles;
    lumped masses are not cells), after checking the groups against the mesh."""
    _check_groups(mesh, groups, clamp)
    n = 0
    for name, group in groups.items():
        cells = mesh.groups[name].cells
        if isinstance(group, BeamGroup):
            n += int(cells["line"].shape[0]) if "line" in cells else 0
        elif isinstance(group, ShellGroup):
            n += sum(
                int(cells[k].shape[0]) * (2 if k == "quad" else 1)
                for k in ("triangle", "quad")
                if k in cells
            )
    return n


def frequency_solver(spec: PreprocessSpec, mesh: StructuralMesh):
    """``lowest(n)``: the n lowest natural frequencies of a meshed structure [rad/time],
    values only, for mesh studies — K and M are assembled and K factorized once here."""
    groups = parse_groups(spec.groups, spec.materials, spec.spec_path)
    _check_groups(mesh, groups, spec.clamp.group)
    blocks = element_blocks(mesh, groups)
    system = assembly.assemble_system(blocks, mesh.nodes, clamped_nodes(mesh, spec.clamp))
    factor = modes.factorize(system.reduced(system.stiffness))
    m_red = system.reduced(system.mass)
    return lambda count: modes.lowest_frequencies(factor, m_red, count)


def build_from_mesh(
    mesh: StructuralMesh,
    groups: dict[str, StructuralGroup],
    clamp: ClampSelector,
    modes_spec,
    *,
    load_set_count: int = 21,
    units: str = "SI",
    name: str = "structure",
    timer: StageTimer | None = None,
    output_points: np.ndarray | None = None,
    spec_output_points=(),
) -> tuple[FlexibleBodyModel, dict[str, float], int, int]:
    """Everything after the mesh stage (also usable with programmatic meshes).

    ``output_points`` (p, 3) and ``spec_output_points`` (the spec's ``[output]
    points``): positions whose nearest nodes get second-order (foreshortening)
    matrices (:mod:`preprocess.second_order`).

    Returns
    -------
    model, checks, n_dofs (free), n_cells
    """
    timer = timer or StageTimer(quiet=True)
    with timer.stage("assemble K, M"):
        _check_groups(mesh, groups, clamp.group)
        blocks = element_blocks(mesh, groups)
        clamp_nodes = clamped_nodes(mesh, clamp)
        system = assembly.assemble_system(blocks, mesh.nodes, clamp_nodes)
        k_red = system.reduced(system.stiffness)
        m_red = system.reduced(system.mass)
    with timer.stage("factorize K"):
        factor = modes.factorize(k_red)
    all_loads = loads.unit_load_vectors(system)  # (6n, 21)
    n_sets = load_set_count
    with timer.stage("modes"):
        momentum = -all_loads[system.free_dofs, :3].T  # Σ dm N: ∫ φ dm = rows @ φ
        basis = modes.compute_modes(factor, m_red, modes_spec, momentum)
    with timer.stage(f"static solves ({n_sets} sets)"):
        static_red = factor.solve(all_loads[system.free_dofs, :n_sets], what="unit load sets")
        static = system.expand(static_red)
    shapes_full = system.expand(basis.vectors)
    nu = basis.omega.size
    with timer.stage("geometric stiffness"):
        s_computed = geometric_stiffness.motion_stiffness(blocks, static, shapes_full)
    with timer.stage("second-order points"):
        point_nodes, point_matrices = second_order_point_matrices(
            mesh.nodes,
            (spec_output_points, output_points),
            dofs_per_node=DOFS_PER_NODE,
            n_modes=nu,
            solve=lambda f: system.expand(factor.solve(f[system.free_dofs], what="point loads")),
            project=lambda d: geometric_stiffness.motion_stiffness(blocks, d, shapes_full),
            constrained_dofs=np.setdiff1d(
                np.arange(DOFS_PER_NODE * system.n_nodes), system.free_dofs
            ),
        )
    with timer.stage("invariants"):
        inv = invariants.structural_invariants(system, shapes_full)
        gram = basis.vectors.T @ (m_red @ basis.vectors)
    motion_stiffness = np.zeros((N_LOAD_SETS, nu, nu))
    motion_stiffness[:n_sets] = s_computed
    modal_forcing = np.zeros((nu, N_LOAD_SETS))
    modal_forcing[:, :n_sets] = shapes_full.T @ all_loads[:, :n_sets]
    status = (STATUS_COMPUTED,) * n_sets + (STATUS_COUPLES_NEGLECTED,) * (N_LOAD_SETS - n_sets)
    per_node = shapes_full.reshape(system.n_nodes, DOFS_PER_NODE, nu)
    n_cells = sum(b.n_elements for b in blocks if b.family != "mass")
    scale = max(np.abs(s_computed).max(), 1e-300)
    checks = {
        "orthonormality_error": float(np.abs(gram - np.eye(nu)).max()),
        "rotary_modal_mass_max": float(
            np.abs(np.diag(invariants.rotary_modal_mass(system, shapes_full))).max()
        ),
        "max_abs_S": float(scale),
    }
    metadata = {
        "name": name,
        "element": "; ".join(f"{b.group}: {b.family}" for b in blocks),
        "n_cells": int(n_cells),
        "n_dofs": int(system.free_dofs.size),
        "families": ", ".join(sorted({b.family for b in blocks})),
        "load_set_count": int(n_sets),
        "preprocess_wall_time_s": 0.0,
    }
    model = FlexibleBodyModel(
        nodes=mesh.nodes,
        omega=basis.omega,
        phi=per_node[:, :3],
        psi=per_node[:, 3:],
        mass=inv.mass,
        first_moment=inv.first_moment,
        inertia=inv.inertia,
        modal_momentum=inv.modal_momentum,
        modal_angular_momentum=inv.modal_angular_momentum,
        modal_first_moment=inv.modal_first_moment,
        modal_second_moment=inv.modal_second_moment,
        modal_cross_moment=inv.modal_cross_moment,
        motion_stiffness=motion_stiffness,
        load_set_status=status,
        modal_forcing=modal_forcing,
        units=Units(units),
        metadata=metadata,
        second_order_nodes=point_nodes,
        second_order_matrices=point_matrices,
    )
    return model, checks, int(system.free_dofs.size), int(n_cells)


def build_structural_model(
    spec: PreprocessSpec,
    output: str | Path | None = None,
    *,
    quiet: bool = False,
    load_set_count: int | None = None,
    output_points: np.ndarray | None = None,
) -> PipelineReport:
    """Build (and optionally write) the model of a beam/shell/mass structure.

    Parameters
    ----------
    spec : PreprocessSpec
        With ``groups`` (raw ``[groups.<name>]`` tables); ``[mesh] size`` applies,
        ``order`` and ``element`` are ignored (first-order cells; quads are split
        into triangles).
    output : path, optional
        Model file to write atomically.
    quiet : bool
    load_set_count : {12, 21}, optional
        Overrides ``spec.load_sets["count"]`` (default 21).
    output_points : (p, 3) array, optional
        Output points that get second-order matrices (see :func:`build_from_mesh`),
        besides the spec's ``[output] points``.

    Raises
    ------
    InputError
        Bad group tables, mesh/group mismatches, solids mixed in, a part not
        connected to the clamp, a singular stiffness.
    """
    t0 = time.perf_counter()
    timer = StageTimer(quiet=quiet)
    groups = parse_groups(spec.groups, spec.materials, spec.spec_path)
    if load_set_count is None:
        load_set_count = parse_load_set_count(getattr(spec, "load_sets", None), spec.spec_path)
    else:
        load_set_count = parse_load_set_count({"count": load_set_count}, spec.spec_path)
    with timer.stage("mesh"):
        mesh = read_structural_mesh(spec.mesh)
    model, checks, n_dofs, n_cells = build_from_mesh(
        mesh,
        groups,
        spec.clamp,
        spec.modes,
        load_set_count=load_set_count,
        units=spec.units,
        name=spec.name,
        timer=timer,
        output_points=output_points,
        spec_output_points=spec.output_points,
    )
    model.metadata["source"] = str(spec.mesh.source)
    model.metadata["materials"] = "; ".join(
        f"{g}: E={m.youngs_modulus:g} nu={m.poisson_ratio:g} rho={m.density:g}"
        for g, m in spec.materials.items()
    )
    for stage, seconds in timer.timings.items():
        model.metadata[f"time_{stage.split(' ')[0].replace(',', '')}_s"] = round(seconds, 4)
    out_path = None
    if output is not None:
        with timer.stage("write model"):
            model.metadata["preprocess_wall_time_s"] = round(time.perf_counter() - t0, 3)
            out_path = write_model(output, model)
    return PipelineReport(model, out_path, dict(timer.timings), n_dofs, n_cells, checks)
