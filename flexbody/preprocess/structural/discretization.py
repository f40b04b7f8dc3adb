"""The structural family behind the
:class:`flexbody.preprocess.discretization.Discretization` interface.

Beams, shells/membranes and lumped masses (:mod:`.beam`, :mod:`.shell`, :mod:`.mass`)
on gmsh's points/lines/triangles/quads by physical group (:mod:`.mesh`), assembled into
sparse K and M on the free DOFs (:mod:`.assembly`), ONE SuperLU factorization of K for
the eigenpairs (ARPACK shift-invert, or a dense solve for small systems) and every
static solve (:mod:`.modes`), the 21 unit load sets (:mod:`.loads`), S⁽ᵏ⁾ from the
element resultants (:mod:`.geometric_stiffness`) and the invariants with rotary inertia
(:mod:`.invariants`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flexbody.core.errors import InputError
from flexbody.core.model import N_LOAD_SETS, STATUS_ROTARY_NEGLECTED

from ..section_checks import warn_implausible_sections
from ..spec import ClampSelector, PreprocessSpec
from . import assembly, beam, geometric_stiffness, invariants, loads, mass, modes, shell, stress
from .elements import DOFS_PER_NODE, ElementBlock
from .mesh import StructuralMesh
from .spec import (
    BeamGroup,
    MassGroup,
    ShellGroup,
    StructuralGroup,
    parse_groups,
    parse_load_set_count,
)

__all__ = [
    "StructuralFamily",
    "check_groups",
    "clamped_nodes",
    "count_cells",
    "element_blocks",
]

_KIND_OF_FAMILY = {
    "beam": ("line",),
    "shell": ("triangle", "quad"),
    "membrane": ("triangle", "quad"),
    "mass": ("point",),
}
_DIM_OF_FAMILY = {"beam": 1, "shell": 2, "membrane": 2, "mass": 0}


def clamped_nodes(mesh: StructuralMesh, clamp: ClampSelector) -> np.ndarray:
    """Nodes of the clamp: a node selector where one is given, else the physical group
    (any dimension).

    Raises
    ------
    InputError
        No such group and no selector, a selector matching nothing, or the
        ``surfaces`` selector (CAD faces mean nothing for beams).
    """
    selector = any(v is not None for v in (clamp.plane, clamp.box, clamp.nearest, clamp.surfaces))
    group = mesh.groups.get(clamp.group)
    if not selector and group is not None and group.cells:
        return group.node_indices()
    x = mesh.nodes
    tol = clamp.tolerance_for(float(np.linalg.norm(np.ptp(x, axis=0))))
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


def check_groups(mesh: StructuralMesh, groups: dict[str, StructuralGroup], clamp: str) -> None:
    """Refuse groups the mesh lacks, wrong cell dimensions, solids and untabled surfaces."""
    solids = sorted(n for n, g in mesh.groups.items() if g.dim == 3)
    if solids:
        raise InputError(
            f"{mesh.source}: solid (3-D) groups {solids} are mixed with the structural groups "
            f"{sorted(groups)} but the spec has no [couplings]: say how the structure attaches "
            'to the solid ([couplings.<name>] kind = "rbe2" | "rbe3" with node and face, or '
            'kind = "shared" with group, for conformal meshes; see docs/structural.md), or '
            "model the body with one kind (solids through [materials] only, or "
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


def element_blocks(
    mesh: StructuralMesh,
    groups: dict[str, StructuralGroup],
    *,
    units: str | None = None,
    where: str = "",
) -> list[ElementBlock]:
    """One :class:`ElementBlock` per group (beams, shells/membranes, masses).

    Warns first (:func:`flexbody.preprocess.section_checks.warn_implausible_sections`) of
    a beam section or a shell thickness that no beam or shell theory describes on the
    group's mesh (a unit slip, most likely); ``units`` (the spec's unit system) names the
    likely slip, ``where`` (the spec file) starts the message.
    """
    warn_implausible_sections(
        groups,
        mesh.nodes,
        {
            name: np.concatenate([c.ravel() for c in mesh.groups[name].cells.values()])
            for name in groups
            if name in mesh.groups and mesh.groups[name].cells
        },
        units,
        where,
    )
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
    """Beam and shell cells as :class:`StructuralFamily` counts them (quads = 2 triangles;
    lumped masses are not cells), after checking the groups against the mesh."""
    check_groups(mesh, groups, clamp)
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


class StructuralFamily(modes.FactorizedOperators):
    """A meshed structure of beams, shells, membranes and masses.

    Parameters
    ----------
    mesh : StructuralMesh
    groups : dict of str to StructuralGroup
        Parsed ``[groups.<name>]`` tables.
    clamp : ClampSelector
    load_set_count : {12, 21}
        12: rotatory inertia neglected in the load sets (paper Eq. 42): the 9 couple
        sets are stored as zero with :data:`flexbody.core.model.STATUS_ROTARY_NEGLECTED`.
    units : str, optional
        The spec's unit system, for the likely unit slip of a section warning
        (:func:`element_blocks`).
    where : str
        The spec file, for the messages.

    Raises
    ------
    InputError
        Groups that do not match the mesh, solids mixed in, a part not held by the
        clamp, a singular stiffness.
    """

    family = "structural"

    def __init__(
        self,
        mesh: StructuralMesh,
        groups: dict[str, StructuralGroup],
        clamp: ClampSelector,
        *,
        load_set_count: int = 21,
        units: str | None = None,
        where: str = "",
    ):
        check_groups(mesh, groups, clamp.group)
        self.mesh = mesh
        self.groups = groups
        self.blocks = element_blocks(mesh, groups, units=units, where=where)
        clamp_nodes = clamped_nodes(mesh, clamp)
        self.system = assembly.assemble_system(self.blocks, mesh.nodes, clamp_nodes)
        n_active = 3 * mesh.nodes.shape[0] + 3 * int(self.system.rotation_active.sum())
        self.n_dofs = int(self.system.free_dofs.size)
        self.n_free = self.n_dofs
        self.n_clamped = n_active - self.n_free
        self.n_nodes = int(mesh.nodes.shape[0])
        self.n_clamped_nodes = int(np.unique(clamp_nodes).size)
        self.clamp_summary = (
            f"[clamp] {clamp.describe()} takes {self.n_clamped} of the {n_active} DOFs "
            f"({np.unique(clamp_nodes).size} nodes)"
        )
        self.n_cells = sum(b.n_elements for b in self.blocks if b.family != "mass")
        self.node_coordinates = mesh.nodes
        self.load_set_count = int(load_set_count)
        self.exact_zero_sets = {
            k: STATUS_ROTARY_NEGLECTED for k in range(self.load_set_count, N_LOAD_SETS)
        }
        self.unavailable_sets: dict[int, str] = {}
        self.dofs_per_node = DOFS_PER_NODE
        self.constrained_node_dofs = np.setdiff1d(
            np.arange(self.system.n_dofs), self.system.free_dofs
        )
        self.metadata = {
            "element": "; ".join(f"{b.group}: {b.family}" for b in self.blocks),
            "n_cells": int(self.n_cells),
            "n_dofs": int(self.n_free),
            "families": ", ".join(sorted({b.family for b in self.blocks})),
            "load_set_count": int(self.load_set_count),
        }
        self._k = self.system.reduced(self.system.stiffness)
        self._m = self.system.reduced(self.system.mass)
        self._factor = None if self.n_free == 0 else modes.factorize(self._k)
        self._unit_loads = None

    @classmethod
    def from_spec(cls, spec: PreprocessSpec, mesh: StructuralMesh) -> StructuralFamily:
        """The family of a spec's ``[groups]``, ``[clamp]`` and ``[load_sets]`` on ``mesh``."""
        groups = parse_groups(spec.groups, spec.materials, spec.spec_path)
        count = parse_load_set_count(getattr(spec, "load_sets", None), spec.spec_path)
        return cls(
            mesh,
            groups,
            spec.clamp,
            load_set_count=count,
            units=spec.units,
            where=str(spec.spec_path) if spec.spec_path else "",
        )

    # -------------------------------------------------------------- operators
    def to_node_space(self, columns: np.ndarray) -> np.ndarray:
        """(6n, m) from free-DOF columns (zeros at held DOFs)."""
        return self.system.expand(np.asarray(columns))

    def from_node_space(self, columns: np.ndarray) -> np.ndarray:
        """The free-DOF rows of (6n, m) node-major columns."""
        return np.asarray(columns)[self.system.free_dofs]

    def stiffness_times(self, columns: np.ndarray) -> np.ndarray:
        """``K @ columns`` on the free DOFs."""
        return np.asarray(self._k @ columns)

    def mass_times(self, columns: np.ndarray) -> np.ndarray:
        """``M @ columns`` on the free DOFs (rotary inertia included)."""
        return np.asarray(self._m @ columns)

    def unit_loads(self) -> np.ndarray:
        """(n_free, 21) unit loads; the couple sets zero when ``load_set_count = 12``."""
        if self._unit_loads is None:
            out = loads.unit_load_vectors(self.system)[self.system.free_dofs]
            out[:, self.load_set_count :] = 0.0
            self._unit_loads = out
        return self._unit_loads

    def momentum_rows(self) -> np.ndarray:
        """(3, n_free): ``Σ dm N`` so that ``rows @ φ = ∫ φ dm``."""
        return -self.unit_loads()[:, :3].T  # the 3 uniform-acceleration sets, cached

    # --------------------------------------------------------- per-basis terms
    def motion_stiffness(
        self, static: np.ndarray, modes_: np.ndarray, progress: Callable | None = None
    ) -> np.ndarray:
        """(m, ν, ν) from the element resultants of each static response."""
        if static.shape[1] == 0:
            return np.zeros((0, modes_.shape[1], modes_.shape[1]))
        return geometric_stiffness.motion_stiffness(
            self.blocks, self.system.expand(static), self.system.expand(modes_)
        )

    def stress_at_nodes(self, node_indices: np.ndarray, columns: np.ndarray) -> list:
        """Beam section resultants or shell surface stresses of free-DOF columns (n_free, m)
        at the nodes (:func:`flexbody.preprocess.structural.stress.node_stresses`)."""
        cells = {}
        for name, group in self.groups.items():
            own = self.mesh.groups[name].cells
            if isinstance(group, BeamGroup):
                cells[name] = own["line"]
            elif isinstance(group, ShellGroup):
                nodes = self.mesh.nodes
                cells[name] = shell.triangulate(own.get("triangle"), own.get("quad"), nodes)
        return stress.node_stresses(
            self.groups, self.mesh.nodes, cells, node_indices, self.system.expand(columns)
        )

    def invariants(self, modes_: np.ndarray):
        """m, c, J, C, Γ, D, E, g from the mass quadrature points (rotary inertia included)."""
        return invariants.structural_invariants(self.system, self.system.expand(modes_))

    def mode_shapes(self, modes_: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(φ, ψ) at the nodes, each (n, 3, ν)."""
        per_node = self.system.expand(modes_).reshape(
            self.system.n_nodes, DOFS_PER_NODE, modes_.shape[1]
        )
        return per_node[:, :3], per_node[:, 3:]

    def rotary_inertia_share(self, modes_: np.ndarray) -> float:
        """max_j ψ_jᵀ dI ψ_j: the rotary-inertia part of each mode's unit modal mass."""
        if modes_.shape[1] == 0:
            return 0.0
        full = self.system.expand(modes_)
        return float(np.abs(np.diag(invariants.rotary_modal_mass(self.system, full))).max())
