"""The flexible-body model and its HDF5 file format (schema 2; schema 1 still read).

This is the only module that knows the file layout; ``preprocess`` writes models
through :func:`write_model` and ``dynamics`` reads them with :func:`read_model`.
The layout is documented in ``docs/model-format.md``.  Schema 2 adds the typed
``/build`` record (:class:`~flexbody.core.build_record.BuildRecord`: input digests,
fidelity, chosen time step, static-correction sets, truncation errors, versions); a
schema-1 file reads with a record rebuilt from its old metadata keys (``recorded`` False).
Other issues' optional datasets are optional, documented groups of schema 2.

Conventions (docs/design.md §2, §4, §5): all vectors in the body frame B with origin O;
modes mass-normalized (``Φᵀ M Φ = I``); the 21 motion-stiffness matrices in the
order k = 1..21 of docs/design.md §2 (a0 components, then D_aj column by column, then
the 9 inertia-couple coefficients).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import h5py
import numpy as np

from .atomic import remove_stale_temporaries, temporary_path
from .build_record import BuildRecord, InputFile
from .errors import ModelFileError
from .units import Units

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "READABLE_MAJOR_VERSIONS",
    "N_LOAD_SETS",
    "LOAD_SET_NAMES",
    "FlexibleBodyModel",
    "write_model",
    "read_model",
    "cross_moment_from_second_moment",
    "angular_momentum_from_first_moment",
    "STATUS_COMPUTED",
    "STATUS_NO_ROTARY",
    "STATUS_ROTARY_NEGLECTED",
    "INVARIANT_FIELDS",
    "status_is_exact_zero",
    "build_record_from_metadata",
    "SYMMETRY_TOLERANCE",
    "motion_stiffness_asymmetry",
    "STRESS_KIND_SOLID",
    "STRESS_KIND_BEAM",
    "STRESS_KIND_SHELL",
    "STRESS_KIND_NONE",
    "STRESS_COMPONENTS",
    "SOLID_STRESS_COMPONENTS",
    "BEAM_RESULTANT_COMPONENTS",
    "BEAM_SECTION_FIELDS",
    "SHELL_STRESS_COMPONENTS",
    "PointStressShapes",
    "BodyStressShapes",
]

FORMAT_NAME = "flexbody-model"
FORMAT_VERSION = "2.0"
#: Major versions :func:`read_model` reads (1: no ``/build`` record).
READABLE_MAJOR_VERSIONS = ("1", "2")
N_LOAD_SETS = 21

_AXES = ("1", "2", "3")
#: Human-readable names of the 21 load sets, index k-1 (docs/design.md §2).
LOAD_SET_NAMES: tuple[str, ...] = (
    tuple(f"a0_{a}" for a in _AXES)
    + tuple(f"D_{a}{j}" for j in _AXES for a in _AXES)
    + tuple(f"couple_{i}" for i in range(1, 10))
)

STATUS_COMPUTED = "computed"
STATUS_NO_ROTARY = "not computed (no rotational inertia)"
#: Couple sets of a body whose rotatory inertia the model neglects (paper Eq. 42,
#: ``[load_sets] count = 12``): S⁽ᵏ⁾ and the forcing are stored as zero.
STATUS_ROTARY_NEGLECTED = (
    "not computed: zero by paper Eq. 42 (rotatory inertia neglected, [load_sets] count = 12)"
)

#: The eight rigid and modal inertia invariants of docs/design.md §4, as attribute names of
#: :class:`FlexibleBodyModel` (the one list: builders pass exactly these).
INVARIANT_FIELDS: tuple[str, ...] = (
    "mass",
    "first_moment",
    "inertia",
    "modal_momentum",
    "modal_angular_momentum",
    "modal_first_moment",
    "modal_second_moment",
    "modal_cross_moment",
)


#: Kinds of output-point stress shapes (docs/model-format.md, "Stress at output points").
STRESS_KIND_SOLID = "solid"
STRESS_KIND_BEAM = "beam"
STRESS_KIND_SHELL = "shell"
#: Output nodes where the build forms no stress (a membrane, a lumped mass, a mixed body).
STRESS_KIND_NONE = "none"
#: Solid stress components in B's axes (Voigt order), the suffixes of the results columns.
SOLID_STRESS_COMPONENTS: tuple[str, ...] = ("s11", "s22", "s33", "s23", "s13", "s12")
#: Beam section resultants in the element's axes (x along the element): axial force,
#: shear forces along y and z, torque, bending moments about y and z.
BEAM_RESULTANT_COMPONENTS: tuple[str, ...] = ("N", "Q2", "Q3", "T", "M2", "M3")
#: Beam section data stored per point for the fibre stress: area, second moments about
#: the element's y and z, the extreme fibres' max |y| and max |z| (NaN: not known), and
#: 1 for a round section (tube), 0 otherwise.
BEAM_SECTION_FIELDS: tuple[str, ...] = ("A", "Iy", "Iz", "cy", "cz", "round")
#: Shell (and membrane) stress at the top (+ normal) and bottom surfaces, B's axes.
SHELL_STRESS_COMPONENTS: tuple[str, ...] = tuple(
    f"{side}_{c}" for side in ("top", "bot") for c in SOLID_STRESS_COMPONENTS
)
#: Components of each kind.
STRESS_COMPONENTS: dict[str, tuple[str, ...]] = {
    STRESS_KIND_SOLID: SOLID_STRESS_COMPONENTS,
    STRESS_KIND_BEAM: BEAM_RESULTANT_COMPONENTS,
    STRESS_KIND_SHELL: SHELL_STRESS_COMPONENTS,
    STRESS_KIND_NONE: (),
}


def status_is_exact_zero(status: str) -> bool:
    """True for a load-set status whose S⁽ᵏ⁾ and forcing are zero by the theory
    (no rotational inertia, or rotatory inertia neglected by Eq. 42), so a scene
    exciting that set is still simulated exactly by the model."""
    return status in (STATUS_NO_ROTARY, STATUS_ROTARY_NEGLECTED)


def cross_moment_from_second_moment(second_moment: np.ndarray) -> np.ndarray:
    """``g_jk = ∫ φ_j × φ_k dm`` from ``E_jk = ∫ φ_j φ_kᵀ dm``.

    Parameters
    ----------
    second_moment : (ν, ν, 3, 3) array
        ``E[j, k] = ∫ φ_j φ_kᵀ dm``.

    Returns
    -------
    (ν, ν, 3) array
        ``g[j, k, a] = ε_abc E[j, k, b, c]``.
    """
    e = second_moment
    return np.stack(
        [
            e[..., 1, 2] - e[..., 2, 1],
            e[..., 2, 0] - e[..., 0, 2],
            e[..., 0, 1] - e[..., 1, 0],
        ],
        axis=-1,
    )


def angular_momentum_from_first_moment(first_moment: np.ndarray) -> np.ndarray:
    """``Γ_j = ∫ r × φ_j dm`` from ``D_j = ∫ φ_j rᵀ dm`` (no rotary inertia).

    Parameters
    ----------
    first_moment : (ν, 3, 3)
        ``D[j, c, b] = ∫ φ_j,c r_b dm``.

    Returns
    -------
    (ν, 3) array
        ``(r × φ)_a = ε_abc r_b φ_c``.
    """
    d = first_moment
    return np.stack(
        [d[:, 2, 1] - d[:, 1, 2], d[:, 0, 2] - d[:, 2, 0], d[:, 1, 0] - d[:, 0, 1]], axis=-1
    )


def _as_float(name: str, value, shape: tuple[int | None, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, arr.shape, strict=False)
    ):
        want = "(" + ", ".join("·" if s is None else str(s) for s in shape) + ")"
        raise ModelFileError(f"model field {name!r} has shape {arr.shape}, expected {want}")
    if not np.all(np.isfinite(arr)):
        raise ModelFileError(f"model field {name!r} contains NaN or Inf")
    return arr


@dataclass(frozen=True)
class PointStressShapes:
    """Stress shapes of one kind of output point (the optional ``/stress/<kind>`` group).

    The stress at the point is recovered in the mode-acceleration form
    ``σ(t) = Σ_i q_i σ_i + Σ_k A_k r⁽ᵏ⁾`` with ``r⁽ᵏ⁾ = σ⁽ᵏ⁾ − Σ_i σ_i (Φᵀf⁽ᵏ⁾)_i / ω_i²``
    (docs/theory.md §8; :mod:`flexbody.dynamics.stress`).  The file stores σ_i and σ⁽ᵏ⁾,
    not r⁽ᵏ⁾, so the residual is right for whatever modes a scene keeps.

    Shapes use ``p`` points of this kind, ``c`` components
    (:data:`STRESS_COMPONENTS`, 0 for :data:`STRESS_KIND_NONE`) and ``ν`` modes.

    Attributes
    ----------
    kind : str
        :data:`STRESS_KIND_SOLID` (components σ11, σ22, σ33, σ23, σ13, σ12 in B's axes
        [stress]), :data:`STRESS_KIND_BEAM` (section resultants N, Q2, Q3, T, M2, M3 in the
        element's axes [force, force·length]), :data:`STRESS_KIND_SHELL` (the six
        components in B's axes at the top, then the bottom surface [stress]) or
        :data:`STRESS_KIND_NONE` (no stress there).
    nodes : (p,) int
        Output nodes (indices into the model's nodes).
    modal : (p, c, ν)
        σ_i: the stress of basis vector i at each node [stress per unit modal coordinate].
    static : (p, c, 21)
        σ⁽ᵏ⁾: the stress of the static response ``K⁻¹ f⁽ᵏ⁾`` of unit load set k (zero where
        the set has no load) [stress per unit A_k].
    static_available : (21,) bool
        Whether σ⁽ᵏ⁾ is known (solved, or zero by the theory); a set not available has no
        residual, and a run that excites it is flagged.
    yield_strength : (p,)
        The material's yield strength at the node (smallest of the cells there) [stress];
        NaN where the spec gives none.
    section : (p, 6)
        Beams: :data:`BEAM_SECTION_FIELDS` (A, Iy, Iz, cy, cz, round) of the element at the
        node [length², length⁴, length⁴, length, length, 1]; (p, 0) for other kinds.
    axes : (p, 3, 3)
        Rows: the axes the components refer to, B components (solids: b1, b2, b3; beams:
        the element's x, y, z); shells: the first element's x, y and normal z at the node,
        which points to the top surface (the components are in B's axes).
    static_correction_vectors : int
        Basis vectors that were static-correction vectors when the shapes were built:
        a set of the build record's ``static_correction_sets`` has zero residual only while
        a model keeps all of them.
    reason : str
        Why a :data:`STRESS_KIND_NONE` group has no stress (empty otherwise).
    """

    kind: str
    nodes: np.ndarray
    modal: np.ndarray
    static: np.ndarray
    static_available: np.ndarray
    yield_strength: np.ndarray
    section: np.ndarray
    axes: np.ndarray
    static_correction_vectors: int = 0
    reason: str = ""

    def __post_init__(self) -> None:
        if self.kind not in STRESS_COMPONENTS:
            raise ModelFileError(
                f"stress kind {self.kind!r} is not one of {sorted(STRESS_COMPONENTS)}"
            )
        nodes = np.asarray(self.nodes)
        if nodes.ndim != 1 or (nodes.size and nodes.dtype.kind not in "iu"):
            raise ModelFileError(f"stress nodes ({self.kind}) must be a 1-D integer array")
        nodes = nodes.astype(np.int64)
        p, c = nodes.size, len(STRESS_COMPONENTS[self.kind])
        name = f"stress {self.kind}"
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "modal", _as_float(f"{name} modal", self.modal, (p, c, None)))
        object.__setattr__(
            self, "static", _as_float(f"{name} static", self.static, (p, c, N_LOAD_SETS))
        )
        available = np.asarray(self.static_available, dtype=bool).reshape(-1)
        if available.shape != (N_LOAD_SETS,):
            raise ModelFileError(f"stress static_available needs {N_LOAD_SETS} flags")
        object.__setattr__(self, "static_available", available)
        strength = np.asarray(self.yield_strength, dtype=float).reshape(-1)
        if strength.shape != (p,) or np.any(strength[np.isfinite(strength)] <= 0):
            raise ModelFileError(
                f"stress yield_strength ({self.kind}) must be {p} positive numbers or NaN"
            )
        object.__setattr__(self, "yield_strength", strength)
        width = len(BEAM_SECTION_FIELDS) if self.kind == STRESS_KIND_BEAM else 0
        section = np.asarray(self.section, dtype=float)
        if section.shape != (p, width) or np.any(np.isinf(section)):
            raise ModelFileError(
                f"stress {self.kind} section must be ({p}, {width}) numbers (NaN: unknown fibre)"
            )
        object.__setattr__(self, "section", section)
        object.__setattr__(self, "axes", _as_float(f"{name} axes", self.axes, (p, 3, 3)))
        object.__setattr__(self, "static_correction_vectors", int(self.static_correction_vectors))
        object.__setattr__(self, "reason", str(self.reason))

    @property
    def components(self) -> tuple[str, ...]:
        """Component names (:data:`STRESS_COMPONENTS` of the kind)."""
        return STRESS_COMPONENTS[self.kind]

    def select_modes(self, idx: np.ndarray) -> PointStressShapes:
        """The shapes of the modes ``idx`` (their order)."""
        return dataclasses.replace(self, modal=self.modal[:, :, idx])


@dataclass(frozen=True)
class BodyStressShapes:
    """Element-averaged stress shapes over the whole solid (the optional ``/stress_field``).

    The same recovery as :class:`PointStressShapes` for every cell: the volume average over
    the cell of σ_i and of σ⁽ᵏ⁾, stored in float32 (7 significant digits, far finer than
    the recovery's accuracy) to keep the file small.  ``c`` cells, ``ν`` modes.

    Attributes
    ----------
    centroids : (c, 3) float32
        Cell centroids (mean of the cell's geometry nodes) in B [length].
    modal : (c, 6, ν) float32
        σ11 … σ12 (B's axes) of basis vector i, averaged over the cell [stress per unit q].
    static : (c, 6, 21) float32
        The same of unit load set k's static response [stress per unit A_k].
    static_available : (21,) bool
    yield_strength : (c,) float32
        The cell's material yield strength [stress]; NaN where none is given.
    static_correction_vectors : int
        As :attr:`PointStressShapes.static_correction_vectors`.
    cells : (c, k) int32 or None
        The cells' nodes (indices into the model's nodes, in the order of
        :attr:`cell_type`: VTK's, which XDMF uses), row i the cell of centroid i; None in
        a file written before connectivity was stored.
    cell_type : str
        The XDMF topology name of the cells (a key of :attr:`CELL_NODES`); ``""`` without
        ``cells``.
    """

    #: XDMF topology names of the cells a whole-body stress field may be averaged over,
    #: with their node counts (VTK node order, which XDMF uses).
    CELL_NODES: ClassVar[dict[str, int]] = {
        "Tetrahedron": 4,
        "Hexahedron": 8,
        "Tetrahedron_10": 10,
        "Hexahedron_20": 20,
        "Hexahedron_27": 27,
    }

    centroids: np.ndarray
    modal: np.ndarray
    static: np.ndarray
    static_available: np.ndarray
    yield_strength: np.ndarray
    static_correction_vectors: int = 0
    cells: np.ndarray | None = None
    cell_type: str = ""

    def __post_init__(self) -> None:
        modal = np.asarray(self.modal, dtype=np.float32)
        c = modal.shape[0] if modal.ndim == 3 else -1
        checks = {
            "centroids": (np.asarray(self.centroids, dtype=np.float32), (c, 3)),
            "modal": (modal, (c, 6, modal.shape[-1] if modal.ndim == 3 else -1)),
            "static": (np.asarray(self.static, dtype=np.float32), (c, 6, N_LOAD_SETS)),
            "yield_strength": (np.asarray(self.yield_strength, dtype=np.float32), (c,)),
        }
        for name, (value, shape) in checks.items():
            finite = name == "yield_strength" or bool(np.all(np.isfinite(value)))
            if value.shape != shape or not finite:
                raise ModelFileError(
                    f"whole-body stress {name} has shape {value.shape}, expected {shape} "
                    "(finite numbers)"
                )
            object.__setattr__(self, name, value)
        available = np.asarray(self.static_available, dtype=bool).reshape(-1)
        if available.shape != (N_LOAD_SETS,):
            raise ModelFileError(f"whole-body stress static_available needs {N_LOAD_SETS} flags")
        object.__setattr__(self, "static_available", available)
        object.__setattr__(self, "static_correction_vectors", int(self.static_correction_vectors))
        self._check_cells(c)

    def _check_cells(self, c: int) -> None:
        """``cells`` (c, k) non-negative ints with k the node count of ``cell_type``."""
        if self.cells is None:
            if self.cell_type:
                raise ModelFileError(
                    f"whole-body stress cell_type {self.cell_type!r} without cells"
                )
            return
        if self.cell_type not in self.CELL_NODES:
            raise ModelFileError(
                f"whole-body stress cell_type {self.cell_type!r} is none of "
                f"{sorted(self.CELL_NODES)}"
            )
        raw = np.asarray(self.cells)
        k = self.CELL_NODES[self.cell_type]
        if raw.shape != (c, k) or not np.issubdtype(raw.dtype, np.integer) or np.any(raw < 0):
            raise ModelFileError(
                f"whole-body stress cells have shape {raw.shape} ({raw.dtype}), expected "
                f"({c}, {k}) non-negative node indices for {self.cell_type}"
            )
        object.__setattr__(self, "cells", raw.astype(np.int32))

    @property
    def n_cells(self) -> int:
        return int(self.centroids.shape[0])

    @property
    def nbytes(self) -> int:
        """Bytes of the arrays (what the file and the memory hold)."""
        cells = 0 if self.cells is None else self.cells.nbytes
        return int(self.centroids.nbytes + self.modal.nbytes + self.static.nbytes + cells)

    def select_modes(self, idx: np.ndarray) -> BodyStressShapes:
        """The shapes of the modes ``idx``."""
        return dataclasses.replace(self, modal=self.modal[:, :, idx])


@dataclass(frozen=True)
class FlexibleBodyModel:
    """Modal model of one flexible body with its motion-stiffness matrices.

    Shapes use ``n`` nodes and ``ν`` modes; units are those of :attr:`units`.

    Attributes
    ----------
    nodes : (n, 3)
        Undeformed node coordinates in B, origin O [length].
    omega : (ν,)
        Natural frequencies of the body clamped at O, ascending [rad/time].
    phi : (n, 3, ν)
        Translational mode shapes at the nodes, mass-normalized.
    psi : (n, 3, ν)
        Rotational mode shapes (zeros where a node has no rotation DOFs).
    mass : float
        Total mass ``m`` [mass].
    first_moment : (3,)
        ``c = ∫ r dm`` [mass·length].
    inertia : (3, 3)
        ``J = ∫ (r·r U − r rᵀ) dm + ∫ dI`` about O [mass·length²].
    modal_momentum : (ν, 3)
        ``C_j = ∫ φ_j dm`` [√mass].
    modal_angular_momentum : (ν, 3)
        ``Γ_j = ∫ r × φ_j dm + ∫ dI ψ_j``.
    modal_first_moment : (ν, 3, 3)
        ``D_j = ∫ φ_j rᵀ dm``.
    modal_second_moment : (ν, ν, 3, 3)
        ``E_jk = ∫ φ_j φ_kᵀ dm`` (dimensionless with mass-normalized modes).
    modal_cross_moment : (ν, ν, 3)
        ``g_jk = ∫ φ_j × φ_k dm``.
    motion_stiffness : (21, ν, ν)
        ``S⁽ᵏ⁾ = Φᵀ K_G⁽ᵏ⁾ Φ`` for unit load set k (zeros where not computed).
    load_set_status : tuple of 21 str
        ``"computed"`` or why a set was not computed.
    modal_forcing : (ν, 21)
        ``Φᵀ f⁽ᵏ⁾`` for unit load set k.
    units : Units
    metadata : mapping of str to str, int or float
        Provenance (source mesh, material, timings, ...).
    mesh_attributes : mapping of str to str, float or array
        Attributes of ``/mesh`` (docs/model-format.md): where the nodes came from —
        the CAD unit, bounding box, the placement of B in the CAD frame
        (``placement_origin`` (3,), ``placement_axes`` (3, 3), rows b1..b3), the
        clamped area and the CAD's mass and centre of mass.  Optional.
    static_correction_modes : (r,) int
        0-based indices of the basis vectors that are static-correction vectors (static
        responses to unit load sets, not vibration modes); empty when none.
    second_order_nodes : (p,) int array
        Output nodes that carry second-order (foreshortening) matrices; empty
        when the model was built without output points.
    second_order_matrices : (p, 3, ν, ν)
        ``S_P,e = Φᵀ K_G(σ_P,e) Φ`` for the unit point load at node P along
        b_e: ``e·u₂(P) = −½ qᵀ S_P,e q`` (docs/theory.md).
    build : BuildRecord
        How the model was built (inputs by digest, fidelity, time step, static-correction
        sets, truncation errors, versions): ``/build``.
    grid_ids : (n,) int or None
        The NASTRAN grid id of each node (models built from a deck: ``/mesh/grid_ids``);
        None otherwise.
    stress : tuple of PointStressShapes
        Stress shapes at the output nodes, one entry per kind (optional ``/stress``; empty
        when the model was built without output points or before stresses existed).
    stress_field : BodyStressShapes or None
        Element-averaged stress shapes over the whole solid (optional ``/stress_field``,
        built on request: the spec's ``[output] whole_body_stress = true``).
    """

    nodes: np.ndarray
    omega: np.ndarray
    phi: np.ndarray
    psi: np.ndarray
    mass: float
    first_moment: np.ndarray
    inertia: np.ndarray
    modal_momentum: np.ndarray
    modal_angular_momentum: np.ndarray
    modal_first_moment: np.ndarray
    modal_second_moment: np.ndarray
    modal_cross_moment: np.ndarray
    motion_stiffness: np.ndarray
    load_set_status: tuple[str, ...]
    modal_forcing: np.ndarray
    units: Units = field(default_factory=Units)
    metadata: Mapping[str, str | int | float] = field(default_factory=dict)
    mesh_attributes: Mapping[str, str | float | np.ndarray] = field(default_factory=dict)
    static_correction_modes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    second_order_nodes: np.ndarray | None = None
    second_order_matrices: np.ndarray | None = None
    build: BuildRecord = field(default_factory=BuildRecord)
    grid_ids: np.ndarray | None = None
    stress: tuple[PointStressShapes, ...] = ()
    stress_field: BodyStressShapes | None = None

    def __post_init__(self) -> None:
        n = np.asarray(self.nodes).shape[0] if np.ndim(self.nodes) == 2 else None
        nu = np.asarray(self.omega).shape[0] if np.ndim(self.omega) == 1 else None
        checks = {
            "nodes": (None, 3),
            "omega": (None,),
            "phi": (n, 3, nu),
            "psi": (n, 3, nu),
            "first_moment": (3,),
            "inertia": (3, 3),
            "modal_momentum": (nu, 3),
            "modal_angular_momentum": (nu, 3),
            "modal_first_moment": (nu, 3, 3),
            "modal_second_moment": (nu, nu, 3, 3),
            "modal_cross_moment": (nu, nu, 3),
            "motion_stiffness": (N_LOAD_SETS, nu, nu),
            "modal_forcing": (nu, N_LOAD_SETS),
        }
        for name, shape in checks.items():
            object.__setattr__(self, name, _as_float(name, getattr(self, name), shape))
        mass = float(self.mass)
        if not np.isfinite(mass) or mass <= 0.0:
            raise ModelFileError(f"model mass must be positive and finite, got {self.mass!r}")
        object.__setattr__(self, "mass", mass)
        status = tuple(str(s) for s in self.load_set_status)
        if len(status) != N_LOAD_SETS:
            raise ModelFileError(f"load_set_status needs {N_LOAD_SETS} entries, got {len(status)}")
        object.__setattr__(self, "load_set_status", status)
        if np.any(self.omega < 0) or np.any(np.diff(self.omega) < 0):
            raise ModelFileError("model frequencies 'omega' must be non-negative and ascending")
        object.__setattr__(self, "metadata", dict(self.metadata))
        object.__setattr__(self, "mesh_attributes", dict(self.mesh_attributes))
        object.__setattr__(
            self, "static_correction_modes", _as_mode_indices(self.static_correction_modes, nu)
        )
        self._check_second_order(n, nu)
        if self.grid_ids is not None:
            ids = np.asarray(self.grid_ids)
            if ids.dtype.kind not in "iu" or ids.shape != (np.asarray(self.nodes).shape[0],):
                raise ModelFileError(
                    f"grid_ids must be ({np.asarray(self.nodes).shape[0]},) integers, got "
                    f"{ids.dtype} {ids.shape}"
                )
            object.__setattr__(self, "grid_ids", ids.astype(np.int64))
        self._check_stress(n, nu)

    def _check_stress(self, n_nodes: int | None, nu: int | None) -> None:
        """The optional stress shapes: one group per kind, ν modes, nodes in range."""
        groups = tuple(self.stress or ())
        kinds = [g.kind for g in groups]
        if len(set(kinds)) != len(kinds):
            raise ModelFileError(f"stress shapes hold a kind twice: {kinds}")
        for g in groups:
            if not isinstance(g, PointStressShapes):
                raise ModelFileError("stress must be a tuple of PointStressShapes")
            if nu is not None and g.modal.shape[2] != nu:
                raise ModelFileError(
                    f"stress {g.kind} modal has {g.modal.shape[2]} modes, the model {nu}"
                )
            if g.nodes.size and (
                g.nodes.min() < 0 or (n_nodes is not None and g.nodes.max() >= n_nodes)
            ):
                raise ModelFileError(
                    f"stress {g.kind} nodes {g.nodes.tolist()} out of range for {n_nodes} nodes"
                )
        object.__setattr__(self, "stress", groups)
        field_ = self.stress_field
        if field_ is not None:
            if not isinstance(field_, BodyStressShapes):
                raise ModelFileError("stress_field must be a BodyStressShapes")
            if nu is not None and field_.modal.shape[2] != nu:
                raise ModelFileError(
                    f"whole-body stress has {field_.modal.shape[2]} modes, the model {nu}"
                )

    def stress_of(self, kind: str) -> PointStressShapes | None:
        """The stress shapes of ``kind``, or None when the model has none of it."""
        return next((g for g in self.stress if g.kind == kind), None)

    @property
    def stress_nodes(self) -> np.ndarray:
        """(q,) every output node the stress shapes cover, kind ``none`` included."""
        if not self.stress:
            return np.zeros(0, dtype=np.int64)
        return np.concatenate([g.nodes for g in self.stress])

    def _check_second_order(self, n_nodes: int | None, nu: int | None) -> None:
        """Normalize the optional second-order datasets (empty when absent)."""
        nodes = self.second_order_nodes
        nodes = np.zeros(0, dtype=np.int64) if nodes is None else np.asarray(nodes)
        if nodes.ndim != 1 or (nodes.size and nodes.dtype.kind not in "iu"):
            raise ModelFileError(
                f"second_order_nodes must be a 1-D integer array, got shape {nodes.shape} "
                f"of {nodes.dtype}"
            )
        nodes = nodes.astype(np.int64)
        if nodes.size and (nodes.min() < 0 or (n_nodes is not None and nodes.max() >= n_nodes)):
            raise ModelFileError(
                f"second_order_nodes {nodes.tolist()} out of range for {n_nodes} nodes"
            )
        matrices = self.second_order_matrices
        if matrices is None or nodes.size == 0:
            matrices = np.zeros((nodes.size, 3, nu or 0, nu or 0))
        matrices = _as_float("second_order_matrices", matrices, (nodes.size, 3, nu, nu))
        object.__setattr__(self, "second_order_nodes", nodes)
        object.__setattr__(self, "second_order_matrices", matrices)

    # ------------------------------------------------------------------ views
    @property
    def n_vibration_modes(self) -> int:
        """Number of basis vectors that are vibration modes (ν − static-correction vectors)."""
        return self.n_modes - int(self.static_correction_modes.size)

    @property
    def n_modes(self) -> int:
        """Number of modes ν."""
        return int(self.omega.shape[0])

    @property
    def n_nodes(self) -> int:
        """Number of nodes n."""
        return int(self.nodes.shape[0])

    @property
    def load_sets_computed(self) -> np.ndarray:
        """(21,) bool: which S⁽ᵏ⁾ hold computed values."""
        return np.array([s == STATUS_COMPUTED for s in self.load_set_status])

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_arrays(
        cls,
        *,
        omega,
        mass: float,
        first_moment,
        inertia,
        modal_momentum,
        modal_first_moment,
        modal_second_moment,
        motion_stiffness,
        modal_forcing=None,
        modal_angular_momentum=None,
        modal_cross_moment=None,
        nodes=None,
        phi=None,
        psi=None,
        load_set_status=None,
        units: Units | str = "SI",
        metadata: Mapping[str, str | int | float] | None = None,
    ) -> FlexibleBodyModel:
        """Build a model from arrays (no FE), e.g. the paper's simple example.

        Missing pieces get their consistent defaults: ``Γ_j = ε : D_j`` (i.e.
        ``∫ r × φ_j dm``, no rotary inertia), ``g`` from ``E``, one node at O with
        zero mode shapes, all 21 sets flagged computed, and ``modal_forcing``
        from the invariants (``Φᵀ f⁽ᵏ⁾ = −C`` for k ≤ 3 and ``−D_j[a, b]`` for
        the D sets, zero for couple sets).
        """
        omega = np.asarray(omega, dtype=float)
        nu = omega.shape[0]
        d = np.asarray(modal_first_moment, dtype=float)
        c_modal = np.asarray(modal_momentum, dtype=float)
        if modal_angular_momentum is None:
            modal_angular_momentum = angular_momentum_from_first_moment(d)
        e = np.asarray(modal_second_moment, dtype=float)
        if modal_cross_moment is None:
            modal_cross_moment = cross_moment_from_second_moment(e)
        if nodes is None:
            nodes = np.zeros((1, 3))
        nodes = np.asarray(nodes, dtype=float)
        if phi is None:
            phi = np.zeros((nodes.shape[0], 3, nu))
        if psi is None:
            psi = np.zeros((nodes.shape[0], 3, nu))
        if modal_forcing is None:
            modal_forcing = np.zeros((nu, N_LOAD_SETS))
            modal_forcing[:, 0:3] = -c_modal
            for j in range(3):
                for a in range(3):
                    modal_forcing[:, 3 + 3 * j + a] = -d[:, a, j]
        if load_set_status is None:
            load_set_status = (STATUS_COMPUTED,) * N_LOAD_SETS
        return cls(
            nodes=nodes,
            omega=omega,
            phi=phi,
            psi=psi,
            mass=mass,
            first_moment=first_moment,
            inertia=inertia,
            modal_momentum=c_modal,
            modal_angular_momentum=modal_angular_momentum,
            modal_first_moment=d,
            modal_second_moment=e,
            modal_cross_moment=modal_cross_moment,
            motion_stiffness=motion_stiffness,
            load_set_status=tuple(load_set_status),
            modal_forcing=modal_forcing,
            units=units if isinstance(units, Units) else Units(units),
            metadata=metadata or {},
        )

    # -------------------------------------------------------------- truncation
    def select_modes(self, indices) -> FlexibleBodyModel:
        """A model keeping only the modes ``indices`` (in the given order)."""
        idx = np.asarray(indices, dtype=int)
        if idx.ndim != 1 or idx.size == 0:
            raise ModelFileError("select_modes needs a non-empty 1-D list of mode indices")
        if np.any(idx < 0) or np.any(idx >= self.n_modes):
            raise ModelFileError(
                f"mode indices {idx.tolist()} out of range: the model has {self.n_modes} modes"
            )
        ix = np.ix_(idx, idx)
        return dataclasses.replace(
            self,
            omega=self.omega[idx],
            phi=self.phi[:, :, idx],
            psi=self.psi[:, :, idx],
            modal_momentum=self.modal_momentum[idx],
            modal_angular_momentum=self.modal_angular_momentum[idx],
            modal_first_moment=self.modal_first_moment[idx],
            modal_second_moment=self.modal_second_moment[ix],
            modal_cross_moment=self.modal_cross_moment[ix],
            motion_stiffness=self.motion_stiffness[:, idx][:, :, idx],
            modal_forcing=self.modal_forcing[idx],
            static_correction_modes=np.flatnonzero(np.isin(idx, self.static_correction_modes)),
            second_order_matrices=self.second_order_matrices[:, :, idx][:, :, :, idx],
            stress=tuple(g.select_modes(idx) for g in self.stress),
            stress_field=None if self.stress_field is None else self.stress_field.select_modes(idx),
        )

    def truncated(self, n_modes: int, *, cluster_tol: float = 1e-3) -> FlexibleBodyModel:
        """The first ``n_modes`` modes; refuses to cut inside a frequency cluster.

        Parameters
        ----------
        n_modes : int
            Number of modes kept, 1 ≤ n_modes ≤ ν.
        cluster_tol : float
            Two frequencies within this relative distance form a cluster
            (repeated frequencies: their modes are arbitrary mixtures of the
            pair and must be kept together, docs/design.md §7).
        """
        if not 1 <= n_modes <= self.n_modes:
            raise ModelFileError(
                f"cannot keep {n_modes} modes: the model has {self.n_modes} "
                f"(choose 1..{self.n_modes})"
            )
        if n_modes < self.n_modes:
            w_in, w_out = self.omega[n_modes - 1], self.omega[n_modes]
            if abs(w_out - w_in) <= cluster_tol * max(abs(w_out), 1e-300):
                raise ModelFileError(
                    f"keeping {n_modes} modes would split the repeated-frequency cluster "
                    f"ω{n_modes} = {w_in:.6g}, ω{n_modes + 1} = {w_out:.6g} rad/s; "
                    f"keep {n_modes - 1} or {n_modes + 1} modes (or more) instead"
                )
        return self.select_modes(np.arange(n_modes))


# ------------------------------------------------------------------ file I/O
#: dataset path -> model attribute
_DATASETS: dict[str, str] = {
    "/mesh/nodes": "nodes",
    "/modes/omega": "omega",
    "/modes/phi": "phi",
    "/modes/psi": "psi",
    "/inertia/c": "first_moment",
    "/inertia/J": "inertia",
    "/inertia/C": "modal_momentum",
    "/inertia/Gamma": "modal_angular_momentum",
    "/inertia/D": "modal_first_moment",
    "/inertia/E": "modal_second_moment",
    "/inertia/g": "modal_cross_moment",
    "/motion_stiffness/S": "motion_stiffness",
    "/loads/modal_forcing": "modal_forcing",
}
_REQUIRED = (*_DATASETS, "/inertia/m", "/motion_stiffness/status")
#: Optional (additive, schema 1.x): second-order output matrices (docs/model-format.md).
_SECOND_ORDER_NODES = "/second_order/nodes"
_SECOND_ORDER_MATRICES = "/second_order/S"
_BUILD = "/build"
_GRID_IDS = "/mesh/grid_ids"
#: Optional (schema 2): stress shapes at the output nodes, a subgroup per kind.
_STRESS = "/stress"
#: Optional (schema 2): element-averaged stress shapes over the whole solid.
_STRESS_FIELD = "/stress_field"


def _as_mode_indices(value, nu: int | None) -> np.ndarray:
    """Sorted unique 0-based mode indices as int64, refusing non-integers and out-of-range."""
    arr = np.asarray(value)
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer):
        raise ModelFileError(
            f"static_correction_modes must be a 1-D integer array, got {arr.dtype} {arr.shape}"
        )
    if nu is not None and (arr.min() < 0 or arr.max() >= nu):
        raise ModelFileError(
            f"static_correction_modes {arr.tolist()} out of range: the model has {nu} modes"
        )
    return np.unique(arr.astype(np.int64))


#: Relative asymmetry ``max|S − Sᵀ| / max|S|`` above which a file's S⁽ᵏ⁾ is refused.
#: ``S⁽ᵏ⁾ = Φᵀ K_G⁽ᵏ⁾ Φ`` with symmetric ``K_G`` is symmetric up to round-off of
#: the assembly and projection, which is ~1e-12 relative in double precision.
SYMMETRY_TOLERANCE = 1e-8


def motion_stiffness_asymmetry(stiffness: np.ndarray) -> np.ndarray:
    """Relative asymmetry of each ``S⁽ᵏ⁾``.

    Parameters
    ----------
    stiffness : (21, ν, ν) ndarray
        The motion-stiffness matrices.

    Returns
    -------
    (21,) ndarray
        ``max|S − Sᵀ| / max|S|`` per load set; 0 where ``S⁽ᵏ⁾`` is all zeros.
    """
    s = np.asarray(stiffness, dtype=float)
    if s.shape[1] == 0:
        return np.zeros(s.shape[0])
    scale = np.max(np.abs(s), axis=(1, 2))
    skew = np.max(np.abs(s - np.transpose(s, (0, 2, 1))), axis=(1, 2))
    return np.divide(skew, scale, out=np.zeros_like(skew), where=scale > 0)


def _numeric(path: Path, dataset, shape: tuple[int | None, ...]) -> np.ndarray:
    """A dataset's values as float64 after checking dtype and shape, naming the dataset."""
    name = dataset.name
    kind = dataset.dtype.kind
    if kind not in "fiu":
        what = {
            "S": "strings",
            "O": "strings or objects",
            "U": "strings",
            "c": "complex numbers",
            "b": "booleans",
            "V": "a compound type",
        }.get(kind, f"dtype {dataset.dtype}")
        raise ModelFileError(
            f"{path}: dataset {name!r} holds {what} (dtype {dataset.dtype}), expected real "
            "numbers (float64); fix: rebuild the model with `flexbody build`"
        )
    actual = tuple(dataset.shape)
    if len(actual) != len(shape) or any(
        want is not None and want != got for want, got in zip(shape, actual, strict=False)
    ):
        want = "(" + ", ".join("·" if s is None else str(s) for s in shape) + ")"
        raise ModelFileError(
            f"{path}: dataset {name!r} has shape {actual}, expected {want}; fix: rebuild the "
            "model with preprocess"
        )
    values = np.asarray(dataset[()], dtype=float)
    if not np.all(np.isfinite(values)):
        raise ModelFileError(f"{path}: dataset {name!r} contains NaN or Inf")
    return values


def _integers(path: Path, dataset) -> np.ndarray:
    """A 1-D integer dataset as int64, naming it when it is not one."""
    if dataset.ndim != 1:
        raise ModelFileError(
            f"{path}: dataset {dataset.name!r} has shape {dataset.shape}, expected (·,); fix: "
            "rebuild the model with `flexbody build`"
        )
    return np.asarray(dataset[()], dtype=np.int64)


def _checked_datasets(path: Path, f) -> dict[str, np.ndarray]:
    """Every array of the schema, dtype and shape checked; S⁽ᵏ⁾ and J symmetric."""
    for dset in ("/mesh/nodes", "/modes/omega"):
        if not isinstance(f[dset], h5py.Dataset):
            raise ModelFileError(f"{path}: {dset!r} is a group, expected a dataset")
    n = f["/mesh/nodes"].shape[0] if len(f["/mesh/nodes"].shape) == 2 else None
    nu = f["/modes/omega"].shape[0] if len(f["/modes/omega"].shape) == 1 else None
    shapes = {
        "/mesh/nodes": (None, 3),
        "/modes/omega": (None,),
        "/modes/phi": (n, 3, nu),
        "/modes/psi": (n, 3, nu),
        "/inertia/c": (3,),
        "/inertia/J": (3, 3),
        "/inertia/C": (nu, 3),
        "/inertia/Gamma": (nu, 3),
        "/inertia/D": (nu, 3, 3),
        "/inertia/E": (nu, nu, 3, 3),
        "/inertia/g": (nu, nu, 3),
        "/motion_stiffness/S": (N_LOAD_SETS, nu, nu),
        "/loads/modal_forcing": (nu, N_LOAD_SETS),
    }
    values = {}
    for dset, attr in _DATASETS.items():
        if not isinstance(f[dset], h5py.Dataset):
            raise ModelFileError(f"{path}: {dset!r} is a group, expected a dataset")
        values[attr] = _numeric(path, f[dset], shapes[dset])
    omega = values["omega"]
    if np.any(omega < 0) or np.any(np.diff(omega) < 0):
        raise ModelFileError(
            f"{path}: dataset '/modes/omega' must be non-negative and ascending, got "
            f"{np.array2string(omega[:8], precision=6)}; fix: rebuild the model with "
            "`flexbody build`"
        )
    asymmetry = motion_stiffness_asymmetry(values["motion_stiffness"])
    for k in np.nonzero(asymmetry > SYMMETRY_TOLERANCE)[0][:1]:
        raise ModelFileError(
            f"{path}: dataset '/motion_stiffness/S' set {k + 1} ({LOAD_SET_NAMES[k]}) is not "
            f"symmetric: max|S − Sᵀ|/max|S| = {asymmetry[k]:.3g} (allowed "
            f"{SYMMETRY_TOLERANCE:g}); the schema promises S⁽ᵏ⁾ = Φᵀ K_G⁽ᵏ⁾ Φ symmetric; fix: "
            "rebuild the model with `flexbody build`"
        )
    inertia = values["inertia"]
    if np.max(np.abs(inertia - inertia.T)) > SYMMETRY_TOLERANCE * np.max(np.abs(inertia)):
        raise ModelFileError(
            f"{path}: dataset '/inertia/J' is not symmetric; fix: rebuild the model"
        )
    return values


def _checked_status(path: Path, dataset) -> tuple[str, ...]:
    """The 21 load-set status strings, refusing numbers or a wrong count."""
    if not isinstance(dataset, h5py.Dataset) or dataset.dtype.kind not in "SOU":
        raise ModelFileError(
            f"{path}: dataset '/motion_stiffness/status' must hold {N_LOAD_SETS} strings; fix: "
            "rebuild the model with `flexbody build`"
        )
    raw = dataset[()]
    if np.ndim(raw) != 1 or len(raw) != N_LOAD_SETS:
        raise ModelFileError(
            f"{path}: dataset '/motion_stiffness/status' has shape {np.shape(raw)}, expected "
            f"({N_LOAD_SETS},); fix: rebuild the model with `flexbody build`"
        )
    try:
        return tuple(s.decode() if isinstance(s, bytes) else str(s) for s in raw)
    except UnicodeDecodeError as exc:
        raise ModelFileError(
            f"{path}: dataset '/motion_stiffness/status' is not UTF-8 text"
        ) from exc


def write_model(path: str | os.PathLike, model: FlexibleBodyModel) -> Path:
    """Write ``model`` to ``path`` atomically (temporary file, then rename).

    A failure at any point leaves any previous file at ``path`` untouched and
    no partial file behind.

    Returns
    -------
    Path
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    tmp = temporary_path(path)  # NAME.<pid>-<hex>.tmp: a later run can tell it is stale
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT_NAME
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["unit_system"] = model.units.system
            for q in ("length", "mass", "time", "force"):
                f.attrs[f"unit_{q}"] = getattr(model.units, q)
            for dset, attr in _DATASETS.items():
                f.create_dataset(dset, data=getattr(model, attr))
            f.create_dataset("/inertia/m", data=model.mass)
            f.create_dataset("/modes/static_correction", data=model.static_correction_modes)
            if model.grid_ids is not None:
                f.create_dataset(_GRID_IDS, data=np.asarray(model.grid_ids, dtype=np.int64))
            f.create_dataset(
                "/motion_stiffness/status",
                data=np.array(model.load_set_status, dtype=h5py.string_dtype()),
            )
            f["/motion_stiffness"].attrs["load_set_names"] = np.array(
                LOAD_SET_NAMES, dtype=h5py.string_dtype()
            )
            for key, value in model.mesh_attributes.items():
                f["/mesh"].attrs[key] = value
            if model.second_order_nodes.size:
                f.create_dataset(_SECOND_ORDER_NODES, data=model.second_order_nodes)
                f.create_dataset(_SECOND_ORDER_MATRICES, data=model.second_order_matrices)
            for shapes in model.stress:
                _write_stress(f.require_group(_STRESS).create_group(shapes.kind), shapes)
            if model.stress_field is not None:
                _write_stress_field(f.create_group(_STRESS_FIELD), model.stress_field)
            meta = f.create_group("/metadata")
            for key, value in model.metadata.items():
                meta.attrs[key] = value
            _write_build_record(f.create_group(_BUILD), model.build)
            f.flush()
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def read_model(path: str | os.PathLike) -> FlexibleBodyModel:
    """Read a model file, refusing unknown formats, versions and incomplete files.

    Raises
    ------
    ModelFileError
        Naming the file and what is wrong (missing file, wrong ``format``, an
        unsupported major version, a missing dataset).
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(
            f"model file {str(path)!r} does not exist; build it with "
            f"`flexbody build SPEC.toml -o {path}`"
        )
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ModelFileError(f"{path}: not an HDF5 file ({exc})") from exc
    try:
        with f:
            return _read_open(path, f)
    except ModelFileError:
        raise
    except (OSError, KeyError, ValueError, TypeError, AttributeError, UnicodeDecodeError) as exc:
        # a damaged file (truncated, a dataset of another kind): say so, never a traceback
        raise ModelFileError(
            f"{path}: cannot be read as a flexbody model ({type(exc).__name__}: {exc}); fix: "
            "rebuild the model with `flexbody build`"
        ) from exc


def _plain_attributes(node) -> dict:
    """An HDF5 object's attributes as Python values (str for bytes, scalars unwrapped)."""
    out = {}
    for key, value in node.attrs.items():
        if isinstance(value, bytes):
            value = value.decode()
        elif isinstance(value, np.generic):
            value = value.item()
        out[key] = value
    return out


def _read_open(path: Path, f) -> FlexibleBodyModel:
    """The model in the open HDF5 file ``f`` (see :func:`read_model`)."""
    fmt = f.attrs.get("format")
    if isinstance(fmt, bytes):
        fmt = fmt.decode()
    if fmt != FORMAT_NAME:
        raise ModelFileError(
            f"{path}: root attribute 'format' is {fmt!r}, expected {FORMAT_NAME!r} "
            "(not a flexbody model file)"
        )
    version = f.attrs.get("format_version")
    if isinstance(version, bytes):
        version = version.decode()
    major = str(version).split(".")[0]
    if major not in READABLE_MAJOR_VERSIONS:
        raise ModelFileError(
            f"{path}: format_version {version!r} is not supported; this flexbody reads "
            f"major versions {', '.join(READABLE_MAJOR_VERSIONS)} (rebuild the model with "
            "this version: `flexbody build SPEC.toml -o MODEL.h5`)"
        )
    for name in _REQUIRED:
        if name not in f:
            raise ModelFileError(f"{path}: required dataset {name!r} is missing")
    values = _checked_datasets(path, f)
    status = _checked_status(path, f["/motion_stiffness/status"])
    metadata = _plain_attributes(f["/metadata"]) if "/metadata" in f else {}
    mesh_attributes = _plain_attributes(f["/mesh"])
    system = f.attrs.get("unit_system", "SI")
    if isinstance(system, bytes):
        system = system.decode()
    mass = float(_numeric(path, f["/inertia/m"], ()))
    static_correction = (
        _integers(path, f["/modes/static_correction"])
        if "/modes/static_correction" in f
        else np.zeros(0, dtype=np.int64)
    )
    second_order = {}
    if (_SECOND_ORDER_NODES in f) != (_SECOND_ORDER_MATRICES in f):
        raise ModelFileError(
            f"{path}: {_SECOND_ORDER_NODES!r} and {_SECOND_ORDER_MATRICES!r} come together; "
            "one is missing (rebuild the model)"
        )
    if _SECOND_ORDER_NODES in f:
        nodes = f[_SECOND_ORDER_NODES]
        if not isinstance(nodes, h5py.Dataset) or nodes.dtype.kind not in "iu":
            raise ModelFileError(
                f"{path}: dataset {_SECOND_ORDER_NODES!r} must hold integer node indices; fix: "
                "rebuild the model with `flexbody build`"
            )
        nu = values["omega"].shape[0]
        matrices = _numeric(
            path, f[_SECOND_ORDER_MATRICES], (nodes.shape[0] if nodes.ndim else -1, 3, nu, nu)
        )
        asymmetry = motion_stiffness_asymmetry(matrices.reshape(-1, nu, nu))
        if asymmetry.size and asymmetry.max() > SYMMETRY_TOLERANCE:
            k = int(np.argmax(asymmetry))
            raise ModelFileError(
                f"{path}: dataset {_SECOND_ORDER_MATRICES!r} point {k // 3 + 1}, direction "
                f"b{k % 3 + 1} is not symmetric: max|S − Sᵀ|/max|S| = {asymmetry[k]:.3g} "
                f"(allowed {SYMMETRY_TOLERANCE:g}); S_P,e = Φᵀ K_G Φ is symmetric; fix: rebuild "
                "the model with preprocess"
            )
        second_order = {
            "second_order_nodes": _integers(path, nodes),
            "second_order_matrices": matrices,
        }
    grid_ids = _integers(path, f[_GRID_IDS]) if _GRID_IDS in f else None
    stress = _read_stress(path, f[_STRESS]) if _STRESS in f else ()
    stress_field = _read_stress_field(path, f[_STRESS_FIELD]) if _STRESS_FIELD in f else None
    if major == "1" or _BUILD not in f:
        build = build_record_from_metadata(metadata)
    else:
        build = _read_build_record(path, f[_BUILD], status)
    try:
        return FlexibleBodyModel(
            **values,
            mass=mass,
            load_set_status=status,
            units=Units(str(system)),
            metadata=metadata,
            mesh_attributes=mesh_attributes,
            static_correction_modes=static_correction,
            **second_order,
            build=build,
            grid_ids=grid_ids,
            stress=stress,
            stress_field=stress_field,
        )
    except ModelFileError as exc:
        raise ModelFileError(f"{path}: {exc}") from exc


# ------------------------------------------------------------- /stress (schema 2)
def _write_stress(group, shapes: PointStressShapes) -> None:
    """``/stress/<kind>``: the point stress shapes (docs/model-format.md)."""
    group.attrs["components"] = _strings(shapes.components)
    group.attrs["static_correction_vectors"] = shapes.static_correction_vectors
    group.attrs["reason"] = shapes.reason
    group.create_dataset("nodes", data=shapes.nodes)
    group.create_dataset("modal", data=shapes.modal)
    group.create_dataset("static", data=shapes.static)
    group.create_dataset("static_available", data=shapes.static_available.astype(np.int8))
    group.create_dataset("yield_strength", data=shapes.yield_strength)
    group.create_dataset("section", data=shapes.section)
    group.create_dataset("axes", data=shapes.axes)


def _read_stress(path: Path, group) -> tuple[PointStressShapes, ...]:
    """Every ``/stress/<kind>`` subgroup; a malformed one is refused, naming it."""
    out = []
    for kind in group:
        sub = group[kind]
        where = f"{path}: '/stress/{kind}'"
        if kind not in STRESS_COMPONENTS or not isinstance(sub, h5py.Group):
            raise ModelFileError(
                f"{where} is not a stress group of a known kind ({sorted(STRESS_COMPONENTS)}); "
                "fix: rebuild the model with `flexbody build`"
            )
        missing = [n for n in _STRESS_DATASETS if n not in sub]
        if missing:
            raise ModelFileError(f"{where} lacks {missing}; fix: rebuild the model")
        nodes = sub["nodes"]
        if nodes.dtype.kind not in "iu":
            raise ModelFileError(f"{where}/nodes must hold integer node indices")
        attrs = _plain_attributes(sub)
        try:
            out.append(
                PointStressShapes(
                    kind=kind,
                    nodes=_integers(path, nodes),
                    modal=_numeric(path, sub["modal"], (None, None, None)),
                    static=_numeric(path, sub["static"], (None, None, N_LOAD_SETS)),
                    static_available=np.asarray(sub["static_available"][()], dtype=bool),
                    yield_strength=np.asarray(sub["yield_strength"][()], dtype=float),
                    section=np.asarray(sub["section"][()], dtype=float),
                    axes=_numeric(path, sub["axes"], (None, 3, 3)),
                    static_correction_vectors=int(attrs.get("static_correction_vectors", 0)),
                    reason=str(attrs.get("reason", "")),
                )
            )
        except ModelFileError as exc:
            raise ModelFileError(f"{where}: {exc}") from exc
    return tuple(out)


def _write_stress_field(group, shapes: BodyStressShapes) -> None:
    """``/stress_field``: element-averaged stress shapes, float32 (docs/model-format.md)."""
    group.attrs["static_correction_vectors"] = shapes.static_correction_vectors
    group.attrs["components"] = _strings(SOLID_STRESS_COMPONENTS)
    for name in ("centroids", "modal", "static", "yield_strength"):
        group.create_dataset(name, data=getattr(shapes, name), compression="gzip")
    group.create_dataset("static_available", data=shapes.static_available.astype(np.int8))
    if shapes.cells is not None:
        cells = group.create_dataset("cells", data=shapes.cells, compression="gzip")
        cells.attrs["cell_type"] = shapes.cell_type


def _read_stress_field(path: Path, group) -> BodyStressShapes:
    """``/stress_field``, refused in one line when a member is missing or malformed (the
    optional ``cells`` too: a node index beyond ``/mesh/nodes`` is refused)."""
    names = ("centroids", "modal", "static", "static_available", "yield_strength")
    missing = [n for n in names if n not in group]
    if missing:
        raise ModelFileError(f"{path}: '/stress_field' lacks {missing}; fix: rebuild the model")
    cells, cell_type = None, ""
    if "cells" in group:
        cells = np.asarray(group["cells"][()])
        cell_type = group["cells"].attrs.get("cell_type", "")
        cell_type = cell_type.decode() if isinstance(cell_type, bytes) else str(cell_type)
        n_nodes = group.file["/mesh/nodes"].shape[0] if "/mesh/nodes" in group.file else 0
        if cells.size and np.issubdtype(cells.dtype, np.integer) and cells.max() >= n_nodes:
            raise ModelFileError(
                f"{path}: '/stress_field/cells' names node {int(cells.max())} of "
                f"{n_nodes}; fix: rebuild the model"
            )
    try:
        return BodyStressShapes(
            **{n: np.asarray(group[n][()]) for n in names},
            static_correction_vectors=int(group.attrs.get("static_correction_vectors", 0)),
            cells=cells,
            cell_type=cell_type,
        )
    except ModelFileError as exc:
        raise ModelFileError(f"{path}: '/stress_field': {exc}") from exc


_STRESS_DATASETS = (
    "nodes",
    "modal",
    "static",
    "static_available",
    "yield_strength",
    "section",
    "axes",
)


# ------------------------------------------------------------- /build (schema 2)
def _strings(values) -> np.ndarray:
    return np.array([str(v) for v in values], dtype=h5py.string_dtype())


#: ``/build`` attribute of the files whose ``truncation_errors`` hold 0 for a set with a
#: zero static response and NaN only for a set not solved.  Older schema-2 files wrote NaN
#: for both (:func:`_read_truncation_errors` tells them apart from the load-set status).
_TRUNCATION_NAN = "truncation_errors_nan"
_TRUNCATION_NAN_MEANING = "not solved (a zero static response is stored as 0)"


def _stored_errors(errors: Mapping[str, float]) -> np.ndarray:
    """The 21 values of ``/build/truncation_errors``: NaN for a set without an error, 0 for
    a set whose error is NaN (a zero static response: the modes miss none of it)."""
    values = [float(errors.get(n, np.nan)) for n in LOAD_SET_NAMES]
    present = [n in errors for n in LOAD_SET_NAMES]
    return np.array([0.0 if p and np.isnan(v) else v for v, p in zip(values, present, strict=True)])


def _read_truncation_errors(
    errors: np.ndarray, status: Sequence[str], marked: bool
) -> dict[str, float]:
    """The build record's truncation errors from the 21 stored values.

    Parameters
    ----------
    errors : (21,) float
        ``/build/truncation_errors``.
    status : 21 str
        The load-set status (``/motion_stiffness/status``).
    marked : bool
        The file carries :data:`_TRUNCATION_NAN`: NaN means "not solved".  Without it (files
        written before) NaN meant either "not solved" or "a zero static response" (a beam's
        D_12 and D_22, whose load is zero on a line along b1): where the file holds an error
        for any set, it holds one for every set it solved, every computed set among them,
        so a NaN of a computed set is a zero response, error 0.
    """
    finite = np.isfinite(errors)
    zero_response = (
        np.zeros(len(errors), dtype=bool)
        if marked or not finite.any()
        else ~finite & np.array([s == STATUS_COMPUTED for s in status])
    )
    return {
        n: float(e) if ok else 0.0
        for n, e, ok, zero in zip(LOAD_SET_NAMES, errors, finite, zero_response, strict=True)
        if ok or zero
    }


def _write_build_record(group, record: BuildRecord) -> None:
    """``/build``: attributes for the scalars, datasets for the lists (docs/model-format.md)."""
    for key in ("spec_path", "spec_hash", "fidelity", "scene_hash", "time_step_reason"):
        group.attrs[key] = getattr(record, key)
    group.attrs["time_step"] = float(record.time_step)
    files = np.array(
        [[f.path, f.sha256] for f in record.input_files], dtype=h5py.string_dtype()
    ).reshape(-1, 2)
    group.create_dataset("input_files", data=files)
    group.create_dataset("output_points", data=record.output_points)
    group.create_dataset("fidelity_reasons", data=_strings(record.fidelity_reasons))
    group.create_dataset("static_correction_sets", data=_strings(record.static_correction_sets))
    group.create_dataset("truncation_errors", data=_stored_errors(record.truncation_errors))
    group.attrs[_TRUNCATION_NAN] = _TRUNCATION_NAN_MEANING
    versions = group.create_group("versions")
    for name, version in record.versions.items():
        versions.attrs[name] = version


def _read_build_record(path: Path, group, status: Sequence[str]) -> BuildRecord:
    """The record in ``/build`` (every member optional but typed; a wrong type is refused)."""

    def text_list(name: str) -> tuple[str, ...]:
        if name not in group:
            return ()
        raw = group[name][()]
        return tuple(s.decode() if isinstance(s, bytes) else str(s) for s in np.ravel(raw))

    attrs = _plain_attributes(group)
    files = text_list("input_files")
    if len(files) % 2:
        raise ModelFileError(f"{path}: dataset '/build/input_files' must be (k, 2) strings")
    errors = np.full(N_LOAD_SETS, np.nan)  # NaN: the set was not solved
    if "truncation_errors" in group:
        raw = group["truncation_errors"]
        if not isinstance(raw, h5py.Dataset) or raw.dtype.kind != "f" or raw.shape != errors.shape:
            raise ModelFileError(
                f"{path}: dataset '/build/truncation_errors' must hold {N_LOAD_SETS} floats; "
                "fix: rebuild the model with `flexbody build`"
            )
        errors = raw[()]
    points = (
        _numeric(path, group["output_points"], (None, 3))
        if "output_points" in group
        else np.zeros((0, 3))
    )
    try:
        return BuildRecord(
            spec_path=str(attrs.get("spec_path", "")),
            spec_hash=str(attrs.get("spec_hash", "")),
            input_files=tuple(
                InputFile(a, b) for a, b in zip(files[::2], files[1::2], strict=True)
            ),
            output_points=points,
            fidelity=str(attrs.get("fidelity", "manual")),
            fidelity_reasons=text_list("fidelity_reasons"),
            scene_hash=str(attrs.get("scene_hash", "")),
            time_step=float(attrs.get("time_step", np.nan)),
            time_step_reason=str(attrs.get("time_step_reason", "")),
            static_correction_sets=text_list("static_correction_sets"),
            truncation_errors=_read_truncation_errors(
                errors, status, _TRUNCATION_NAN in group.attrs
            ),
            versions=_plain_attributes(group["versions"]) if "versions" in group else {},
        )
    except (TypeError, ValueError) as exc:
        raise ModelFileError(f"{path}: '/build' record is malformed ({exc})") from exc


def build_record_from_metadata(metadata: Mapping[str, object]) -> BuildRecord:
    """The record of a schema-1 file, from the metadata keys schema 1 kept its decisions in
    (``static_correction_sets`` as a comma string, ``truncation_error_<set>``, ``fidelity``,
    ``auto_time_step``, ``auto_reasons``); no digests, so ``recorded`` is False."""

    def number(value) -> float:
        try:
            return float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            return float("nan")

    errors = {
        name: number(metadata[f"truncation_error_{name}"])
        for name in LOAD_SET_NAMES
        if f"truncation_error_{name}" in metadata
    }
    reasons = str(metadata.get("auto_reasons", ""))
    return BuildRecord(
        fidelity="auto" if metadata.get("fidelity") == "auto" else "manual",
        fidelity_reasons=tuple(r for r in reasons.split(" | ") if r),
        time_step=number(metadata.get("auto_time_step")),
        static_correction_sets=tuple(
            s for s in str(metadata.get("static_correction_sets", "")).split(",") if s
        ),
        # schema 1 wrote a key for every solved set, a float NaN for a zero static response
        # (a beam's D_12, D_22): the modes miss none of it, error 0; text that is no number
        # is left out (not judged)
        truncation_errors={
            k: v if np.isfinite(v) else 0.0
            for k, v in errors.items()
            if np.isfinite(v) or isinstance(metadata[f"truncation_error_{k}"], (float, np.floating))
        },
        recorded=False,
    )
