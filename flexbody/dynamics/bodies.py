"""Several flexible bodies on one rigid hub: placing a body's model in B, uniting models.

Every body's model is stated in its own frame F (origin P, axes f1, f2, f3; nodes, modes,
invariants, the 21 motion-stiffness matrices, modal forcing, second-order point
matrices and stress shapes).  A body rigidly attached to the hub at P (position ``p`` in
B) with axes ``R`` (columns f1, f2, f3 in B's components) is, seen from B, the same
flexible body *placed*: :func:`place_model` states it in B (docs/theory.md §10).

The inertia load of a motion (a_O, α, ω) of B on the placed body is that of the motion
(Rᵀ(a_O + α×p + ω×(ω×p)), Rᵀα, Rᵀω) of F on the body, so the 21 load coefficients of F
are a linear map of B's (:func:`placement_load_map`): ``A_F = T A_B``.  Every quantity
that multiplies the A_k (the S⁽ᵏ⁾, the modal forcing Φᵀf⁽ᵏ⁾, the static stresses σ⁽ᵏ⁾)
maps by the same T.

Several bodies on one hub are the union of the placed bodies (:func:`unite_models`):
nodes and modes concatenated, block-diagonal E, g, S⁽ᵏ⁾ and second-order matrices
(the bodies' supports are disjoint and each is clamped to the hub on its own, so every
cross term is zero), rigid invariants summed.  The modes are sorted by frequency (the
model's convention); :class:`BodyLayout` keeps which modes and nodes are each body's.
The union is ONE model run by the prescribed and free machinery, so the bodies are
coupled through the hub (free or partly free) and both theories and the fast paths
apply unchanged.

What a placed or united model keeps of the stresses: the output-point stress shapes,
with their components in the body's own axes (solids: f1, f2, f3; beams: the element's
axes; ``axes`` rows rotated into B's components) and their static parts mapped by T;
whole-body stress fields (``stress_field``) are dropped (they are one body's cells).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexbody.core.build_record import BuildRecord
from flexbody.core.errors import ModelFileError
from flexbody.core.model import (
    LOAD_SET_NAMES,
    N_LOAD_SETS,
    STATUS_COMPUTED,
    FlexibleBodyModel,
    PointStressShapes,
    status_is_exact_zero,
)

__all__ = [
    "ORTHONORMAL_TOLERANCE",
    "BodyLayout",
    "frame_axes",
    "placement_load_map",
    "place_model",
    "unite_models",
    "body_frame_motion",
    "overlapping_bodies",
    "body_gaps",
    "BodyGap",
    "OVERLAP_FRACTION",
    "OVERLAP_CHECK",
]

#: Largest |RᵀR − U| entry accepted for a body's axes (they are normalized after).
ORTHONORMAL_TOLERANCE = 1e-6
#: Two bodies overlap when nodes of both (away from their clamps) come closer than this
#: fraction of the smaller body's size (its nodes' bounding-box diagonal).
OVERLAP_FRACTION = 0.01
#: Name of the verdict on overlapping bodies (:mod:`flexbody.dynamics.bodies_verdict`).
OVERLAP_CHECK = "bodies_overlap"


def frame_axes(b1, b2) -> np.ndarray:
    """``R`` with columns b1, b2, b3 = b1 × b2 (the body's axes in B).

    Parameters
    ----------
    b1, b2 : (3,) arrays
        The body's first two axes in B's components; unit and orthogonal within
        :data:`ORTHONORMAL_TOLERANCE`.

    Returns
    -------
    (3, 3) ndarray
        Proper orthogonal (det +1), columns re-orthonormalized to round-off.

    Raises
    ------
    ValueError
        If b1, b2 are not orthonormal (the message says by how much).
    """
    b1 = np.asarray(b1, dtype=float).reshape(3)
    b2 = np.asarray(b2, dtype=float).reshape(3)
    errors = (abs(b1 @ b1 - 1.0), abs(b2 @ b2 - 1.0), abs(b1 @ b2))
    if max(errors) > ORTHONORMAL_TOLERANCE:
        raise ValueError(
            f"axes are not orthonormal: |b1|² − 1 = {b1 @ b1 - 1.0:.3g}, "
            f"|b2|² − 1 = {b2 @ b2 - 1.0:.3g}, b1·b2 = {b1 @ b2:.3g} "
            f"(tolerance {ORTHONORMAL_TOLERANCE:g})"
        )
    e1 = b1 / np.linalg.norm(b1)
    e2 = b2 - (e1 @ b2) * e1
    e2 /= np.linalg.norm(e2)
    return np.column_stack([e1, e2, np.cross(e1, e2)])


def _body_coefficients(a: np.ndarray, position: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """F's 21 coefficients from B's (any 21-vector, linearly; docs/theory.md §10).

    ``a`` (21,) in the order of docs/design.md §2: a0 (3), D column by column (9),
    α (3), ω1ω2, ω2ω3, ω3ω1, ω1²−ω2², ω2²−ω3², ω3²−ω1².
    """
    r, p = axes, position
    a0 = a[0:3]
    d = a[3:12].reshape(3, 3).T  # d[b, i] = D_bi (stored column by column)
    alpha = a[12:15]
    # the trace-free part of ω ωᵀ from the six quadratic coefficients
    x = a[15:21]
    dev = np.array(
        [
            [(x[3] - x[5]) / 3.0, x[0], x[2]],
            [x[0], (x[4] - x[3]) / 3.0, x[1]],
            [x[2], x[1], (x[5] - x[4]) / 3.0],
        ]
    )
    a0_f = r.T @ (a0 + d @ p)
    d_f = r.T @ d @ r
    dev_f = r.T @ dev @ r
    quad_f = np.array(
        [
            dev_f[0, 1],
            dev_f[1, 2],
            dev_f[2, 0],
            dev_f[0, 0] - dev_f[1, 1],
            dev_f[1, 1] - dev_f[2, 2],
            dev_f[2, 2] - dev_f[0, 0],
        ]
    )
    return np.concatenate([a0_f, d_f.T.reshape(9), r.T @ alpha, quad_f])


def placement_load_map(position, axes) -> np.ndarray:
    """The 21 × 21 ``T`` with ``A_F = T A_B`` for a body attached at (p, R).

    With F fixed in B at ``p`` with axes ``R`` (columns in B), a motion (a_O, α, ω) of B
    is the motion (Rᵀ(a_O + D p), Rᵀα, Rᵀω) of F, ``D = [α×] + ωωᵀ − |ω|²U``; its
    coefficients are linear in B's: ``a0_F = Rᵀ(a0 + D p)``, ``D_F = Rᵀ D R``,
    ``α_F = Rᵀ α`` and the trace-free part of ``ω_F ω_Fᵀ`` is ``Rᵀ dev(ωωᵀ) R``
    (docs/theory.md §10).  Force sets map to force sets, couple sets to couple sets.

    Parameters
    ----------
    position : (3,) array
        P in B [length].
    axes : (3, 3) array
        R, proper orthogonal.

    Returns
    -------
    (21, 21) ndarray
        ``T[k_F, k_B]``.
    """
    p = np.asarray(position, dtype=float).reshape(3)
    r = np.asarray(axes, dtype=float).reshape(3, 3)
    eye = np.eye(N_LOAD_SETS)
    return np.column_stack([_body_coefficients(eye[k], p, r) for k in range(N_LOAD_SETS)])


def _mapped_status(statuses: Sequence[str], used: np.ndarray) -> str:
    """Status of a mapped set from the statuses of the sets it combines (``used`` mask)."""
    combined = [statuses[k] for k in np.flatnonzero(used)]
    lacking = [s for s in combined if s != STATUS_COMPUTED and not status_is_exact_zero(s)]
    if lacking:
        return lacking[0]
    if any(s == STATUS_COMPUTED for s in combined) or not combined:
        return STATUS_COMPUTED
    return combined[0]


def _placed_record(record: BuildRecord, t: np.ndarray) -> BuildRecord:
    """The build record of a placed body, its per-set entries in B's sets.

    A B set is a static-correction set when every body set it combines is one (its
    static response is then in the basis).  The truncation error of a combination of
    sets is not that of its parts (the norms of the parts enter), so the errors are kept
    only for an identity map (p = 0, R = U) and dropped otherwise: the verdicts that
    need them then say they could not check.
    """
    used = np.abs(t) > 0.0
    corrected = set(record.static_correction_sets)
    sets = tuple(
        LOAD_SET_NAMES[k]
        for k in range(N_LOAD_SETS)
        if used[:, k].any()
        and all(LOAD_SET_NAMES[j] in corrected for j in np.flatnonzero(used[:, k]))
    )
    identity = bool(np.allclose(t, np.eye(N_LOAD_SETS), rtol=0.0, atol=1e-14))
    errors = dict(record.truncation_errors) if identity else {}
    return dataclasses.replace(record, static_correction_sets=sets, truncation_errors=errors)


def _united_record(records: Sequence[BuildRecord]) -> BuildRecord:
    """The union's record: the first body's provenance; static-correction sets those of
    every body; each set's truncation error the largest body's (the union's static
    response is the bodies' direct sum, so e² = Σ e_b² ‖d_b‖² / Σ ‖d_b‖² ≤ max e_b²),
    kept where every body has one."""
    sets = tuple(
        name for name in LOAD_SET_NAMES if all(name in r.static_correction_sets for r in records)
    )
    errors = {
        name: max(float(r.truncation_errors[name]) for r in records)
        for name in LOAD_SET_NAMES
        if all(name in r.truncation_errors for r in records)
    }
    return dataclasses.replace(records[0], static_correction_sets=sets, truncation_errors=errors)


def _place_stress(group: PointStressShapes, r: np.ndarray, t: np.ndarray) -> PointStressShapes:
    used = np.abs(t) > 0.0
    available = np.array(
        [bool(np.all(group.static_available[used[:, k]])) for k in range(N_LOAD_SETS)]
    )
    static = np.einsum("pck,kl->pcl", group.static, t)
    return dataclasses.replace(
        group,
        static=static,
        static_available=available,
        axes=np.einsum("pia,ba->pib", group.axes, r),
    )


def place_model(model: FlexibleBodyModel, position, axes) -> FlexibleBodyModel:
    """The body of ``model`` (stated in its own frame F) attached to B at (p, R).

    Nodes ``p + R r``, ``φ → Rφ``, ``ψ → Rψ``; ``c → m p + R c``; J about O from
    ∫(|p + s|²U − (p + s)(p + s)ᵀ)dm with ``s = R r``; ``C_j → R C_j``,
    ``Γ_j → p × R C_j + R Γ_j``, ``D_j → R C_j pᵀ + R D_j Rᵀ``, ``E_jk → R E_jk Rᵀ``,
    ``g_jk → R g_jk``; ``S⁽ᵏ⁾ → Σ_k' T[k', k] S⁽ᵏ'⁾`` and the forcing ``F → F T``
    (:func:`placement_load_map`); second-order matrices ``S_P,a → Σ_b R_ab S_P,b``;
    stress shapes as the module says (whole-body stress dropped).  Derivation:
    docs/theory.md §10.

    Parameters
    ----------
    model : FlexibleBodyModel
        ν modes, in F.
    position : (3,) array
        P (F's origin, the body's clamp frame) in B [length].
    axes : (3, 3) array
        R: F's axes as columns in B's components, proper orthogonal.

    Returns
    -------
    FlexibleBodyModel
        The same ν modes, in B.
    """
    p = np.asarray(position, dtype=float).reshape(3)
    r = np.asarray(axes, dtype=float).reshape(3, 3)
    if np.max(np.abs(r.T @ r - np.eye(3))) > 1e-9 or np.linalg.det(r) < 0:
        raise ModelFileError("place_model needs proper orthogonal axes (use frame_axes)")
    t = placement_load_map(p, r)
    m = model.mass
    c_s = r @ model.first_moment
    inertia = (
        r @ model.inertia @ r.T
        + m * ((p @ p) * np.eye(3) - np.outer(p, p))
        + 2.0 * (p @ c_s) * np.eye(3)
        - np.outer(p, c_s)
        - np.outer(c_s, p)
    )
    c_modal = model.modal_momentum @ r.T  # rows R C_j
    d_modal = np.einsum("ja,b->jab", c_modal, p) + np.einsum(
        "ab,jbc,dc->jad", r, model.modal_first_moment, r
    )
    gamma = np.cross(p, c_modal) + model.modal_angular_momentum @ r.T
    used = np.abs(t) > 0.0
    status = tuple(_mapped_status(model.load_set_status, used[:, k]) for k in range(N_LOAD_SETS))
    return dataclasses.replace(
        model,
        nodes=p + model.nodes @ r.T,
        phi=np.einsum("ab,nbj->naj", r, model.phi),
        psi=np.einsum("ab,nbj->naj", r, model.psi),
        first_moment=m * p + c_s,
        inertia=0.5 * (inertia + inertia.T),
        modal_momentum=c_modal,
        modal_angular_momentum=gamma,
        modal_first_moment=d_modal,
        modal_second_moment=np.einsum("ab,jkbc,dc->jkad", r, model.modal_second_moment, r),
        modal_cross_moment=model.modal_cross_moment @ r.T,
        motion_stiffness=np.einsum("pk,pij->kij", t, model.motion_stiffness),
        modal_forcing=model.modal_forcing @ t,
        load_set_status=status,
        second_order_matrices=np.einsum("ab,pbij->paij", r, model.second_order_matrices),
        stress=tuple(_place_stress(g, r, t) for g in model.stress),
        stress_field=None,
        mesh_attributes={},
        build=_placed_record(model.build, t),
    )


@dataclass(frozen=True)
class BodyGap:
    """The closest approach of two placed bodies, node to node, away from their clamps.

    Attributes
    ----------
    first, second : str
        The two bodies' names (scene order).
    gap : float
        The smallest distance between a node of one and a node of the other, each
        farther than ``allowance`` from its own attachment point [length]; ``inf`` when
        a body has no node there.
    allowance : float
        :data:`OVERLAP_FRACTION` × the smaller body's size (its nodes' bounding-box
        diagonal) [length].
    """

    first: str
    second: str
    gap: float
    allowance: float

    @property
    def overlapping(self) -> bool:
        """True when the bodies come closer than the allowance."""
        return self.gap < self.allowance


@dataclass(frozen=True, eq=False)
class BodyLayout:
    """Where each body lies in a united model.

    Attributes
    ----------
    names : tuple of str
        The bodies, in the order given.
    mode_indices : tuple of (ν_b,) int arrays
        Each body's modes (its own order) as indices into the united model's modes.
    node_offsets : (n_bodies,) int
        Index of each body's first node in the united model's nodes.
    node_counts : (n_bodies,) int
    positions : (n_bodies, 3)
        Each body's attachment point P in B [length].
    axes : (n_bodies, 3, 3)
        Each body's axes R (columns in B).
    gaps : tuple of BodyGap
        The closest approach of every pair of bodies (:func:`body_gaps`), for the
        ``bodies_overlap`` verdict (:func:`flexbody.dynamics.bodies_verdict.overlap_check`).
    """

    names: tuple[str, ...]
    mode_indices: tuple[np.ndarray, ...]
    node_offsets: np.ndarray
    node_counts: np.ndarray
    positions: np.ndarray
    axes: np.ndarray
    gaps: tuple[BodyGap, ...] = ()

    def body_of_node(self, node: int) -> int:
        """Index of the body a united node belongs to."""
        return int(np.searchsorted(self.node_offsets, node, side="right") - 1)


def _union_status(models: Sequence[FlexibleBodyModel], names: Sequence[str], k: int) -> str:
    statuses = [m.load_set_status[k] for m in models]
    for name, s in zip(names, statuses, strict=True):
        if s != STATUS_COMPUTED and not status_is_exact_zero(s):
            return f"{s} (body {name})"
    if any(s == STATUS_COMPUTED for s in statuses):
        return STATUS_COMPUTED
    return statuses[0]


def _scatter(
    pieces: Sequence[np.ndarray], index: Sequence[np.ndarray], axes_: Sequence[int], total: int
) -> np.ndarray:
    """Per-body arrays put at their union mode positions ``index`` on mode axes ``axes_``.

    Every other entry is zero: the cross terms between bodies vanish (disjoint supports,
    each body clamped to the hub on its own).  Non-mode axes are concatenated (axis 0
    when it is not a mode axis) or shared.
    """
    first = pieces[0]
    concat = 0 not in axes_
    shape = list(first.shape)
    for ax in axes_:
        shape[ax] = total
    if concat:
        shape[0] = sum(p.shape[0] for p in pieces)
    out = np.zeros(shape)
    row = 0
    for piece, idx in zip(pieces, index, strict=True):
        sel: list = [slice(None)] * piece.ndim
        if concat:
            sel[0] = slice(row, row + piece.shape[0])
            row += piece.shape[0]
        grids = np.ix_(*[idx for _ in axes_]) if len(axes_) > 1 else (idx,)
        for ax, g in zip(axes_, grids, strict=True):
            sel[ax] = g
        out[tuple(sel)] = piece  # the mode axes are adjacent: numpy keeps them in place
    return out


def _united_stress(
    models: Sequence[FlexibleBodyModel],
    offsets: np.ndarray,
    index: Sequence[np.ndarray],
    total: int,
) -> tuple[PointStressShapes, ...]:
    kinds: list[str] = []
    for m in models:
        kinds += [g.kind for g in m.stress if g.kind not in kinds]
    groups = []
    for kind in kinds:
        parts = [
            (g, off, idx)
            for m, off, idx in zip(models, offsets, index, strict=True)
            if (g := m.stress_of(kind)) is not None
        ]
        groups.append(
            PointStressShapes(
                kind=kind,
                nodes=np.concatenate([g.nodes + off for g, off, _ in parts]),
                modal=_scatter(
                    [g.modal for g, _, _ in parts], [i for _, _, i in parts], [2], total
                ),
                static=np.concatenate([g.static for g, _, _ in parts]),
                static_available=np.all([g.static_available for g, _, _ in parts], axis=0),
                yield_strength=np.concatenate([g.yield_strength for g, _, _ in parts]),
                section=np.concatenate([g.section for g, _, _ in parts]),
                axes=np.concatenate([g.axes for g, _, _ in parts]),
                static_correction_vectors=sum(g.static_correction_vectors for g, _, _ in parts),
                reason="; ".join(dict.fromkeys(g.reason for g, _, _ in parts if g.reason)),
            )
        )
    return tuple(groups)


def unite_models(
    names: Sequence[str],
    placed: Sequence[FlexibleBodyModel],
    positions,
    axes,
) -> tuple[FlexibleBodyModel, BodyLayout]:
    """One model of several placed bodies clamped to one hub (docs/theory.md §10).

    Parameters
    ----------
    names : sequence of str
        The bodies' names (unique).
    placed : sequence of FlexibleBodyModel
        Each body in B (:func:`place_model`), all in one unit system.
    positions : (n_bodies, 3) array
        Each body's P in B (kept in the layout).
    axes : (n_bodies, 3, 3) array
        Each body's R (kept in the layout).

    Returns
    -------
    (FlexibleBodyModel, BodyLayout)
        The union, its ν = Σ ν_b modes sorted by frequency (ties keep the bodies'
        order), and where each body's modes and nodes are.
    """
    models = list(placed)
    if not models:
        raise ModelFileError("unite_models needs at least one body")
    units = {m.units.system for m in models}
    if len(units) > 1:
        raise ModelFileError(f"bodies in different unit systems {sorted(units)}: rebuild in one")
    sizes = [m.n_modes for m in models]
    total = int(sum(sizes))
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
    omega = np.concatenate([m.omega for m in models])
    order = np.argsort(omega, kind="stable")
    rank = np.empty(total, dtype=np.int64)
    rank[order] = np.arange(total)
    index = [rank[s : s + n] for s, n in zip(starts, sizes, strict=True)]
    counts = np.array([m.n_nodes for m in models], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)

    def modal(attr: str, axes_: Sequence[int]) -> np.ndarray:
        return _scatter([getattr(m, attr) for m in models], index, axes_, total)

    so_nodes = np.concatenate(
        [m.second_order_nodes + off for m, off in zip(models, offsets, strict=True)]
    ).astype(np.int64)
    stiffness = np.stack(
        [
            _scatter([m.motion_stiffness[k] for m in models], index, [0, 1], total)
            for k in range(N_LOAD_SETS)
        ]
    )
    union = FlexibleBodyModel(
        nodes=np.concatenate([m.nodes for m in models]),
        omega=omega[order],
        phi=modal("phi", [2]),
        psi=modal("psi", [2]),
        mass=sum(m.mass for m in models),
        first_moment=sum(m.first_moment for m in models),
        inertia=sum(m.inertia for m in models),
        modal_momentum=modal("modal_momentum", [0]),
        modal_angular_momentum=modal("modal_angular_momentum", [0]),
        modal_first_moment=modal("modal_first_moment", [0]),
        modal_second_moment=modal("modal_second_moment", [0, 1]),
        modal_cross_moment=modal("modal_cross_moment", [0, 1]),
        motion_stiffness=stiffness,
        load_set_status=tuple(_union_status(models, names, k) for k in range(N_LOAD_SETS)),
        modal_forcing=modal("modal_forcing", [0]),
        units=models[0].units,
        metadata={"bodies": ", ".join(names)},
        static_correction_modes=np.sort(
            np.concatenate(
                [i[m.static_correction_modes] for m, i in zip(models, index, strict=True)]
            )
        ).astype(np.int64),
        second_order_nodes=so_nodes,
        second_order_matrices=modal("second_order_matrices", [2, 3]).reshape(
            so_nodes.size, 3, total, total
        ),
        build=_united_record([m.build for m in models]),
        stress=_united_stress(models, offsets, index, total),
    )
    layout = BodyLayout(
        names=tuple(names),
        mode_indices=tuple(index),
        node_offsets=offsets,
        node_counts=counts,
        positions=np.asarray(positions, dtype=float).reshape(-1, 3),
        axes=np.asarray(axes, dtype=float).reshape(-1, 3, 3),
        gaps=tuple(body_gaps(names, models, positions)),
    )
    return union, layout


def body_frame_motion(position, axes, velocity, angular_velocity, acceleration, angular_rate):
    """F's velocity, ω, and their B-frame rates' images for B's (v, ω, v̇, ω̇), F components.

    F fixed in B at (p, R): ``v_P = v + ω × p``, ``ω_F = ω``; in F's components
    ``Rᵀ v_P``, ``Rᵀ ω`` and their rates ``Rᵀ(v̇ + ω̇ × p)``, ``Rᵀ ω̇`` (the derivatives of
    B components, R and p constant in B).  Used to check a placed model against its
    unplaced one under the same physical motion.

    Parameters
    ----------
    position : (3,), axes : (3, 3)
    velocity, angular_velocity, acceleration, angular_rate : (..., 3)
        v, ω, u̇ = dv/dt, ω̇ (B components, time derivatives of the components).

    Returns
    -------
    tuple of four (..., 3) arrays
        F's v, ω, v̇, ω̇ (F components).
    """
    p = np.asarray(position, dtype=float)
    r = np.asarray(axes, dtype=float)
    w = np.asarray(angular_velocity, dtype=float)
    wd = np.asarray(angular_rate, dtype=float)
    v_p = np.asarray(velocity, dtype=float) + np.cross(w, p)
    vd_p = np.asarray(acceleration, dtype=float) + np.cross(wd, p)
    return v_p @ r, w @ r, vd_p @ r, wd @ r


def body_gaps(
    names: Sequence[str],
    placed: Sequence[FlexibleBodyModel],
    positions,
    *,
    fraction: float = OVERLAP_FRACTION,
) -> list[BodyGap]:
    """The closest approach of every pair of placed bodies (each pair once, scene order).

    A body's nodes within ``fraction`` × its size of its own attachment point are its
    clamp and are left out (two bodies attached at one frame touch there by design).
    Node to node only: two bodies whose elements cross between nodes are not found.

    Parameters
    ----------
    names : sequence of str
        The bodies' names.
    placed : sequence of FlexibleBodyModel
        Each body in B (:func:`place_model`).
    positions : (n_bodies, 3) array
        Each body's attachment point P in B [length].
    fraction : float
        Of the smaller body's size (its nodes' bounding-box diagonal): the allowance.

    Returns
    -------
    list of BodyGap
    """
    from scipy.spatial import cKDTree

    pos = np.asarray(positions, dtype=float).reshape(-1, 3)
    sizes = []
    kept = []
    for model, p in zip(placed, pos, strict=True):
        nodes = model.nodes
        size = float(np.linalg.norm(nodes.max(axis=0) - nodes.min(axis=0))) if nodes.size else 0.0
        sizes.append(size)
        kept.append(nodes[np.linalg.norm(nodes - p, axis=1) > fraction * size])
    found = []
    for a in range(len(kept)):
        for b in range(a + 1, len(kept)):
            gap = math.inf
            if kept[a].size and kept[b].size:
                gap = float(np.min(cKDTree(kept[b]).query(kept[a])[0]))
            allowance = fraction * min(sizes[a], sizes[b])
            found.append(BodyGap(names[a], names[b], gap, allowance))
    return found


def overlapping_bodies(
    names: Sequence[str],
    placed: Sequence[FlexibleBodyModel],
    positions,
    *,
    fraction: float = OVERLAP_FRACTION,
) -> list[tuple[str, str, float]]:
    """Pairs of placed bodies whose nodes come closer than ``fraction`` × the smaller body.

    The overlapping pairs of :func:`body_gaps` (clamps left out, node to node only).

    Returns
    -------
    list of (name_a, name_b, distance)
        Each overlapping pair once, with the smallest node distance [length].
    """
    return [
        (g.first, g.second, g.gap)
        for g in body_gaps(names, placed, positions, fraction=fraction)
        if g.overlapping
    ]
