"""Stress at the output points of a deck-built body (docs/stress.md, "Deck models";
docs/nastran.md, "Stress of deck models").

The preprocessor (:func:`flexbody.preprocess.stress.point_stress_shapes`) hands the family
displacement columns on its reduced DOFs — the basis vectors φ_i and the static responses
``K⁻¹ f⁽ᵏ⁾`` — and the family returns the stress of each column at each output grid, from
the very element blocks its ``K`` is assembled of (:class:`DeckFamily`'s ``blocks``) on
the grid DOFs ``u = T u_r``.  A grid that several kinds of element share gets the first
of: a line element's resultants, a shell's surface stresses, a solid's stress components.

**Beams** (CBAR, CBEAM, CROD, CONROD, CTUBE; :mod:`..structural.frame`).  The element's
forces at its grids are ``F = K_e u_e`` (basic components; ``K_e`` the block's element
stiffness, which holds the pins' static condensation and the offsets' rigid links).  The
offset link from grid to element end is rigid and massless, so the end carries the grid's
force and the moment about the end point, ``m_end = M_grid − w × F`` (w the offset, grid
to end).  In the element's axes (rows x, y, z of
:func:`..structural.frame.orthonormal_frames`, the axes the stiffness is built in) the
section resultants — what the material on the +x side exerts on the section, so N > 0 is
tension — are ``R = −(F, m_end)`` at end A and ``R = +(F, m_end)`` at end B, in the order
N, Q2 (along y), Q3 (along z), T, M2 (about y), M3 (about z): the same convention as the
structural family (:mod:`..structural.stress`: ``M2 = −EI₂ w″``, ``M3 = EI₁ v″``).  For an
end-loaded element (the element's exact Timoshenko stiffness) these are the section
forces at the end exactly; inside a member the elements on either side of a grid differ
by the grid's share of the distributed (inertia) load and their mean is the value at the
grid to O(h²).  At a grid of several line elements the first card type present (CBAR,
CBEAM, CROD, CONROD, CTUBE order) and its first element there (deck order) give the axes
and the section, and the elements of that type with the same axes (the member) are
averaged.  The fibre stress uses the section's extreme fibres (:mod:`.section_points`):
``A, I_y = I2, I_z = I1, c_y, c_z, round``.  Where the frame element carries a
neutral axis off its reference line (``FrameElements.neutral_axis`` n, element y, z) the
moments are taken about the centroid, ``M_na = M − n × F``, and C–F from it; where its
section has ``I12 ≠ 0`` the extreme fibres are NaN (the fibre formula holds on principal
axes only: the resultants are given, ``fibre_max`` is not).

**Shells** (CQUAD4 as MITC4, CTRIA3 as MITC3; :mod:`..structural.mindlin_shell`; CQUAD8,
CTRIA6: :mod:`..structural.quadratic_shell`).  A
fibre at height ζ above the grids' plane has the in-plane strain ``ε + ζ κ`` (ε, κ of the
grids' plane: :func:`..structural.mindlin_shell.shell_strain_rows`), and the element's
resultants about that plane are ``N = A ε + B κ``, ``M = B ε + D κ``.  About the middle
surface (ZOFFS ``z0`` above the grids) the moment is ``M_mid = M − z0 N``.

- PSHELL: NASTRAN's fibre stress ``σ(z) = N/T + M_mid z/I``, ``I = (12I/T³) T³/12``, at
  ``z = +T/2`` (top, the side the element normal points to) and ``−T/2`` (bottom):
  ``σ_top,bot = N/T ± 6 M_mid/((12I/T³) T²)``.  For one material (MID1 = MID2, no MID4)
  this is ``Q (ε_mid ± T/2 κ)``, the plane-stress law at the surface
  (``N = T Q ε_mid``, ``M_mid = T³/12 Q κ`` with ``ε_mid = ε + z0 κ``).  A membrane
  (no MID2) has ``M_mid = 0``: top = bottom.
- PCOMP: the outer plies' stresses at the laminate's faces, ``σ_top = Q̄_n (ε + ζ_top κ)``,
  ``σ_bot = Q̄_1 (ε + ζ_bot κ)`` with ``ζ_bot = Z0 + z0`` (Z0 default −T/2),
  ``ζ_top = ζ_bot + T`` and ``Q̄`` the ply's plane-stress matrix in element axes (as the
  laminate is built, :mod:`.shell_cards`).

ε and κ are sampled where the element's stiffness is (MITC4: 2 × 2 Gauss points; MITC3:
constant; CQUAD8: 3 × 3 Gauss points, condensed centre included; CTRIA6: its 6 Gauss
points) and extrapolated to the grid with the fit through the points — bilinear through
MITC4's four (NASTRAN's BILIN corner stress), biquadratic (``r^a s^b``, a, b ≤ 2) through
the CQUAD8's nine, quadratic through the CTRIA6's six: exact interpolations, so a grid's
value is the element's field extrapolated to it (corner and midside grids alike; a
CQUAD8/CTRIA6 takes the mean of its corner thicknesses T1.. as the shells' build does),
rotated to B (``σ_B = Rᵀ σ R``) and averaged over the
shell elements at the grid whose normal is within 10° of the first one's (a fold or a
stiffener's web is not averaged into a skin); an element whose normal points the other
way has its top and bottom swapped, so "top" is the first element's normal side.

**Solids** (CHEXA, CPENTA, CTETRA, CPYRAM; :mod:`..structural.solid_elements`).  The
block's resultant rows are the stress components at each Gauss point per unit element DOF
(incompatible modes included).  Each element's Gauss-point stresses are extrapolated to
the grid by the least-squares fit of the element's corner field in reference coordinates
(hexahedra ``1, ξ, η, ζ, ξη, ηζ, ζξ, ξηζ``; wedges ``1, r, s, t, rt, st``; tetrahedra
``1`` (CTETRA4, one point) or ``1, r, s, t``; pyramids ``1, ξ, η, ζ``) — with 2 × 2 × 2
points on a hexahedron and 6 on a wedge that is the exact interpolation through the
points (NASTRAN's corner stresses) — and averaged over the solid elements at the grid.
Components in B's axes, von Mises in the run.

**Yield strength.** The MAT1 ST (tension) and SC (compression limits, their magnitudes):
``min(ST, SC)`` where both are given, the one given otherwise, NaN where neither is (the
verdict then says "not checked"); SS (shear) is not used: the verdicts compare von Mises
(solids, shell surfaces) or the fibre stress (beams), both normal-stress measures.  A
spec's ``[materials.<name>] yield_strength`` becomes the MAT1's ST = SC before the build
(:mod:`.deck_spec`).  A grid's value is the smallest of the materials of the elements
averaged there (a PCOMP: of its plies' MAT1s; MAT2/MAT8 give NaN).
"""

from __future__ import annotations

import copy

import numpy as np

from flexbody.core.model import (
    STRESS_KIND_BEAM,
    STRESS_KIND_SHELL,
    STRESS_KIND_SOLID,
)

from ..discretization import NodeStress
from ..structural.elements import DOFS_PER_NODE, ElementBlock
from ..structural.frame import orthonormal_frames
from ..structural.mindlin_shell import NODE_POINTS, ShellElements, shell_strain_rows
from ..structural.quadratic_shell import (
    QUADRATIC_NODE_POINTS,
    QuadraticShellElements,
    quadratic_strain_rows,
)
from ..structural.solid_elements import stress_sampling_points
from .laminate import rotate_plane_stress
from .line_cards import LINE_CARDS, _frame_elements
from .section_points import library_extreme_fibres, recovery_point_fibres
from .shell_cards import (
    QUADRATIC_SHELL_CARDS,
    SHELL_CARDS,
    _corner_thickness,
    _material_angle,
    _property_entry,
    section_arrays,
    shell_material,
)

__all__ = ["SHELL_FOLD_COSINE", "deck_node_stresses", "material_yield_strength"]

#: Local axes that differ by less than this (entries of the rotation matrix) are one member's.
_SAME_AXES = 1e-6
#: Shell elements at a grid whose normals are within 10° of the first one's are averaged.
SHELL_FOLD_COSINE = float(np.cos(np.radians(10.0)))
#: Model stress order s11, s22, s33, s23, s13, s12 from the blocks' Voigt xx, yy, zz, xy, yz, zx.
_TO_MODEL = [0, 1, 2, 4, 5, 3]
_VOIGT_PAIRS = (np.array([0, 1, 2, 1, 0, 0]), np.array([0, 1, 2, 2, 2, 1]))


# ------------------------------------------------------------------ materials
def material_yield_strength(deck, mid) -> float:
    """The yield strength of material ``mid``: ``min(ST, SC)`` of a MAT1 (magnitudes; the
    one given if only one is), NaN where neither is given or the material is not a MAT1."""
    card = deck.model.materials.get(int(mid)) if mid is not None else None
    if card is None or type(card).__name__ != "MAT1":
        return np.nan
    given = [abs(float(v)) for v in (card.St, card.Sc) if v is not None and float(v) != 0.0]
    return min(given) if given else np.nan


def _element_nodes(block: ElementBlock) -> np.ndarray:
    """(m, k) the grid of each element node (its first DOF's node)."""
    per = 6 if block.family in ("beam", "shell") else 3
    return block.dofs[:, ::per] // DOFS_PER_NODE


def _cards(deck, name: str) -> list:
    return [e for e in deck.model.elements.values() if type(e).__name__ == name]


# ----------------------------------------------------------------------- beams
def _rod_inertia(area: float, torsion: float) -> float:
    """A positive second moment for a rod's section row (its moments are zero, its fibre
    distances 0: only ``|N|/A`` counts)."""
    return torsion / 2 if torsion > 0 else area**2 / (4 * np.pi)


def _beam_section(
    deck,
    card,
    name: str,
    area: float,
    i1: float,
    i2: float,
    j: float,
    neutral=(0.0, 0.0),
    station: int = 0,
):
    """(A, Iy, Iz, cy, cz, round) and the MAT1 id of one line element (``neutral``: the
    neutral axis from the reference line, element y, z: C–F are taken from it;
    ``station``: which PBEAM/PBEAML station's C–F or dimensions, 0 end A, −1 end B)."""
    if name == "CONROD":
        inertia = _rod_inertia(area, j)
        return np.array([area, inertia, inertia, 0.0, 0.0, 0.0]), card.mid
    prop = deck.model.properties[int(card.pid)]
    kind = type(prop).__name__
    if kind == "PROD":
        inertia = _rod_inertia(area, j)
        return np.array([area, inertia, inertia, 0.0, 0.0, 0.0]), prop.mid
    if kind == "PTUBE":
        ro = float(prop.OD1) / 2
        t = float(prop.t or 0.0)
        ri = ro - t if t > 0 else 0.0
        inertia = np.pi * (ro**4 - ri**4) / 4
        return np.array([area, inertia, inertia, ro, ro, 1.0]), prop.mid
    if kind == "PBAR":
        pts = [(prop.c1, prop.c2), (prop.d1, prop.d2), (prop.e1, prop.e2), (prop.f1, prop.f2)]
        cy, cz = recovery_point_fibres(_from_neutral_axis(pts, neutral))
        rnd = 0.0
    elif kind == "PBEAM":

        def first(v):
            return np.atleast_1d(v if v is not None else [0.0])[station]

        pts = [
            (first(prop.c1), first(prop.c2)),
            (first(prop.d1), first(prop.d2)),
            (first(prop.e1), first(prop.e2)),
            (first(prop.f1), first(prop.f2)),
        ]
        cy, cz = recovery_point_fibres(_from_neutral_axis(pts, neutral))
        rnd = 0.0
    else:  # PBARL, PBEAML
        shape = str(prop.Type if hasattr(prop, "Type") else prop.beam_type).strip().upper()
        dims = np.atleast_2d(np.asarray(prop.dim, dtype=float))[station]
        cy, cz, is_round = library_extreme_fibres(shape, dims)
        rnd = 1.0 if is_round else 0.0
    return np.array([area, i2, i1, cy, cz, rnd]), prop.mid


def _from_neutral_axis(points, neutral) -> list:
    """Recovery points (y, z) from the neutral axis (blank points stay blank)."""
    if not any(v for row in points for v in row if v is not None):
        return points
    n1, n2 = neutral
    return [(float(y or 0.0) - n1, float(z or 0.0) - n2) for y, z in points]


def _neutral_axis(el, e: int) -> np.ndarray:
    """(3,) the neutral axis from the reference line, element axes (0 when the frame
    element has no such offset)."""
    offsets = getattr(el, "neutral_axis", None)
    if offsets is None:
        return np.zeros(3)
    return np.array([0.0, *np.asarray(offsets, dtype=float)[e]])


def _unsymmetric(el, e: int) -> bool:
    """Whether the element's section has I12 ≠ 0 (the fibre formula assumes principal axes)."""
    i12 = getattr(el, "i12", None)
    if i12 is None:
        return False
    return abs(float(i12[e])) > 1e-9 * (float(el.i1[e]) + float(el.i2[e]))


class _LineType:
    """The frame elements of one line card type, as the block was built from them."""

    def __init__(self, disc, name: str, block: ElementBlock):
        s = disc.settings
        self.name = name
        self.block = block
        self.cards = _cards(disc.deck, name)
        self.elements = _frame_elements(
            disc.deck, disc.grids, disc.origin, s.wtmass, s.coupled_mass, name, self.cards
        )
        el = self.elements
        ends = el.grid_positions + el.offsets
        self.frames, _ = orthonormal_frames(
            ends[:, 1] - ends[:, 0], el.orientation, el.label, el.element_ids
        )
        self.nodes = el.nodes


def _line_types(disc) -> list[_LineType]:
    out = []
    for name in LINE_CARDS:
        block = next((b for b in disc.blocks if b.family == "beam" and b.group == name), None)
        if block is not None:
            out.append(_LineType(disc, name, block))
    return out


def _beam_at(line: _LineType, deck, node: int, full: np.ndarray):
    """(resultants (6, k), axes (3, 3), section (6,), yield) of one line type at a grid."""
    at = np.flatnonzero(np.any(line.nodes == node, axis=1))
    if at.size == 0:
        return None
    reference = line.frames[at[0]]
    el = line.elements
    total = np.zeros((6, full.shape[1]))
    count = 0
    strength = np.inf
    for e in at:
        if np.abs(line.frames[e] - reference).max() > _SAME_AXES:
            continue
        forces = line.block.stiffness[e] @ full[line.block.dofs[e]]  # (12, k) at the grids
        end = 0 if line.nodes[e, 0] == node else 1
        force = forces[6 * end : 6 * end + 3]
        moment = forces[6 * end + 3 : 6 * end + 6] - np.cross(
            el.offsets[e, end][:, None], force, axis=0
        )
        f_local, m_local = line.frames[e] @ force, line.frames[e] @ moment
        m_local -= np.cross(_neutral_axis(el, e)[:, None], f_local, axis=0)  # about the centroid
        local = np.vstack([f_local, m_local])
        total += -local if end == 0 else local
        count += 1
        _, mid = _beam_section(
            deck, line.cards[e], line.name, 1.0, 1.0, 1.0, float(el.torsion_constant[e])
        )
        strength = min(strength, material_yield_strength(deck, mid))
    e0 = at[0]
    end0 = 0 if line.nodes[e0, 0] == node else 1
    area, i1, i2, j = (float(v[e0]) for v in (el.area, el.i1, el.i2, el.torsion_constant))
    taper = getattr(el, "taper", None)
    if taper is not None and taper[e0] is not None:  # the section at this grid's end
        here = taper[e0].at(np.array([float(end0)]))
        area, i1, i2, j = (float(here[k][0]) for k in ("area", "i1", "i2", "torsion_constant"))
    section, _ = _beam_section(
        deck,
        line.cards[e0],
        line.name,
        area,
        i1,
        i2,
        j,
        tuple(_neutral_axis(el, e0)[1:]),
        station=-end0,
    )
    if _unsymmetric(el, e0):
        section[3:5] = np.nan  # |N|/A + |M2| cz/Iy + |M3| cy/Iz holds on principal axes only
    return total / count, reference, section, strength


# ---------------------------------------------------------------------- shells
def _fit_matrix(basis, points: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(q,) weights w with ``Σ_q w_q v_q`` the least-squares fit of values at ``points``
    by ``basis`` evaluated at ``target``."""
    a = basis(points)  # (q, b)
    return basis(target[None])[0] @ np.linalg.pinv(a)


def _bilinear(p: np.ndarray) -> np.ndarray:
    r, s = p[:, 0], p[:, 1]
    return np.stack([np.ones_like(r), r, s, r * s], axis=1)


def _biquadratic(p: np.ndarray) -> np.ndarray:
    r, s = p[:, 0], p[:, 1]
    return np.stack([r**a * s**b for a in range(3) for b in range(3)], axis=1)


def _quadratic(p: np.ndarray) -> np.ndarray:
    r, s = p[:, 0], p[:, 1]
    return np.stack([np.ones_like(r), r, s, r * r, r * s, s * s], axis=1)


def _constant(p: np.ndarray) -> np.ndarray:
    return np.ones((p.shape[0], 1))


class _ShellType:
    """Shell elements of one card type at the output grids, rebuilt as the block was."""

    def __init__(self, disc, name: str, block: ElementBlock, wanted: np.ndarray):
        deck, grids, s = disc.deck, disc.grids, disc.settings
        self.block = block
        cards = _cards(deck, name)
        nodes = _element_nodes(block)
        self.k = nodes.shape[1]
        quadratic = name in QUADRATIC_SHELL_CARDS
        corners = {8: 4, 6: 3}.get(self.k, self.k) if quadratic else self.k
        self.index = np.flatnonzero(np.isin(nodes, wanted).any(axis=1))
        self.nodes = nodes[self.index]
        rows, self.surface, self.strength = [], [], []
        blank = np.zeros(self.nodes.shape, dtype=bool)
        positions = grids.positions - disc.origin
        for i, e in enumerate(self.index):
            c = cards[e]
            z0 = float(c.zoffset or 0.0)
            theta = _material_angle(deck, grids, name, c, grids.positions[nodes[e][:corners]])
            prop = deck.model.properties[int(c.pid)]
            kind = type(prop).__name__
            entry = _property_entry(deck, name, c, s.wtmass, s.k6rot, z0, theta)
            thickness = _corner_thickness(deck, name, c, self.k, entry)
            if thickness is not None:  # CQUAD8/CTRIA6: the corners' mean thickness
                entry = _property_entry(deck, name, c, s.wtmass, s.k6rot, z0, theta, thickness)
                prop = copy.copy(prop)
                prop.t = thickness
            rows.append(entry)
            self.surface.append(_surface_law(deck, prop, kind, z0, theta, s.wtmass))
            self.strength.append(_shell_strength(deck, prop, kind))
            if quadratic:
                blank[i] = [
                    j >= corners and (n is None or int(n) == 0) for j, n in enumerate(c.nodes)
                ]
        if self.index.size:
            common = {
                "label": name,
                "element_ids": np.array([int(cards[e].eid) for e in self.index]),
                "nodes": self.nodes,
                "positions": positions[self.nodes],
                **section_arrays(rows),
            }
            if quadratic:
                self.rows = quadratic_strain_rows(
                    QuadraticShellElements(**common, blank=blank if blank.any() else None)
                )
                node_points = QUADRATIC_NODE_POINTS[self.k]
                basis = _biquadratic if self.k == 8 else _quadratic
            else:
                self.rows = shell_strain_rows(ShellElements(**common))
                node_points = NODE_POINTS[self.k]
                basis = _bilinear if self.rows.points.shape[0] == 4 else _constant
            self.abd = [(r["A"], r["B"], r["D"]) for r in rows]
            self.extrapolate = np.stack(
                [_fit_matrix(basis, self.rows.points, corner) for corner in node_points]
            )  # (k, g)


def _surface_law(deck, prop, kind: str, z0: float, theta: float, wtmass: float):
    """A function ``(N, M, ε, κ) (3, c) each → (top, bottom) (3, c)`` in element axes."""
    if kind == "PSHELL":
        t = float(prop.t)
        bends = prop.mid2 is not None
        ratio = 1.0 if prop.twelveIt3 is None else float(prop.twelveIt3)

        def pshell(n, m, eps, kappa):
            if not bends:
                return n / t, n / t
            bend = 6.0 * (m - z0 * n) / (ratio * t**2)
            return n / t + bend, n / t - bend

        return pshell
    here = ("PCOMP", prop.pid)
    mids = [int(m) for m in prop.mids]
    thick = [float(v) for v in prop.thicknesses]
    angles = [float(a or 0.0) for a in prop.thetas]
    lam = (prop.lam or "").strip().upper()
    if lam in ("SMEAR", "SMCORE"):
        # the stacking is not modelled (smeared plies): no ply is at a face, so there is no
        # face stress to report (the grid's stress is kind none, saying so)
        return None
    if lam == "MEM":  # membrane only: the outer plies strain as the middle surface
        q_bot, q_top = (
            rotate_plane_stress(
                shell_material(deck, mids[i], here, wtmass).plane_stress,
                theta + np.radians(angles[i]),
            )
            for i in (0, -1)
        )

        def membrane(n, m, eps, kappa):
            return q_top @ eps, q_bot @ eps

        return membrane
    if lam == "SYM":
        mids, thick, angles = mids + mids[::-1], thick + thick[::-1], angles + angles[::-1]
    total = sum(thick)
    bottom = (-total / 2 if prop.z0 is None else float(prop.z0)) + z0
    q_bot, q_top = (
        rotate_plane_stress(
            shell_material(deck, mids[i], here, wtmass).plane_stress, theta + np.radians(angles[i])
        )
        for i in (0, -1)
    )

    def pcomp(n, m, eps, kappa):
        return q_top @ (eps + (bottom + total) * kappa), q_bot @ (eps + bottom * kappa)

    return pcomp


def _shell_strength(deck, prop, kind: str) -> float:
    mids = [prop.mid1] if kind == "PSHELL" else [int(m) for m in prop.mids]
    values = [material_yield_strength(deck, m) for m in mids]
    return np.nan if any(np.isnan(values)) else min(values)


def _plane_to_b(plane: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(3, c) local plane stress (σx, σy, τxy) → (6, c) B components s11 … s12."""
    c = plane.shape[1]
    local = np.zeros((c, 3, 3))
    local[:, 0, 0], local[:, 1, 1] = plane[0], plane[1]
    local[:, 0, 1] = local[:, 1, 0] = plane[2]
    tensor = np.einsum("ai,kab,bj->kij", frame, local, frame)
    return tensor[:, _VOIGT_PAIRS[0], _VOIGT_PAIRS[1]].T


def _shell_at(types: list[_ShellType], node: int, full: np.ndarray):
    """(stresses (12, c), axes (3, 3), yield) of the shells at a grid, None where there is
    no shell, or :data:`SMEARED` where its only shells are smeared laminates."""
    total = np.zeros((12, full.shape[1]))
    count = 0
    first = None
    strength = np.inf
    smeared = False
    for st in types:
        for i in np.flatnonzero(np.any(st.nodes == node, axis=1)):
            if st.surface[i] is None:  # PCOMP LAM = SMEAR/SMCORE: no face stress
                smeared = True
                continue
            frame = st.rows.frames[i]
            if first is None:
                first = frame
            cosine = float(frame[2] @ first[2])
            if abs(cosine) < SHELL_FOLD_COSINE:
                continue
            corner = int(np.flatnonzero(st.nodes[i] == node)[0])
            w = st.extrapolate[corner]  # (g,)
            u = full[st.block.dofs[st.index[i]]]  # (p, c)
            eps = np.einsum("g,gap->ap", w, st.rows.membrane[i]) @ u  # (3, c)
            kappa = np.einsum("g,gap->ap", w, st.rows.curvature[i]) @ u
            a, b, d = st.abd[i]
            top, bottom = st.surface[i](a @ eps + b @ kappa, b @ eps + d @ kappa, eps, kappa)
            if cosine < 0:
                top, bottom = bottom, top
            total += np.vstack([_plane_to_b(top, frame), _plane_to_b(bottom, frame)])
            count += 1
            strength = min(strength, st.strength[i])
    if first is None:
        return SMEARED if smeared else None
    return total / count, first, strength


#: What :func:`_shell_at` says of a grid whose shells are all smeared laminates.
SMEARED = "smeared"


# ---------------------------------------------------------------------- solids
def _solid_basis(k: int):
    def hexa(p):
        x, y, z = p.T
        one = np.ones_like(x)
        return np.stack([one, x, y, z, x * y, y * z, z * x, x * y * z], axis=1)

    def wedge(p):
        r, s, t = p.T
        return np.stack([np.ones_like(r), r, s, t, r * t, s * t], axis=1)

    def linear(p):
        return np.column_stack([np.ones(p.shape[0]), p])

    if k in (8, 20):
        return hexa
    if k in (6, 15):
        return wedge
    if k == 4:
        return _constant
    return linear  # CTETRA10, CPYRAM5, CPYRAM13


class _SolidType:
    def __init__(self, disc, block: ElementBlock, wanted: np.ndarray):
        self.block = block
        nodes = _element_nodes(block)
        k = nodes.shape[1]
        self.nodes = nodes
        self.index = np.flatnonzero(np.isin(nodes, wanted).any(axis=1))
        points, node_points = stress_sampling_points(k)
        basis = _solid_basis(k)
        self.extrapolate = np.stack([_fit_matrix(basis, points, x) for x in node_points])
        self.n_points = points.shape[0]
        cards = _cards(disc.deck, f"{block.group}{k}")
        deck = disc.deck
        self.strength = {
            int(e): material_yield_strength(deck, deck.model.properties[int(cards[e].pid)].mid)
            for e in self.index
        }


def _solid_at(types: list[_SolidType], node: int, full: np.ndarray):
    total = np.zeros((6, full.shape[1]))
    count = 0
    strength = np.inf
    for st in types:
        for e in st.index[np.any(st.nodes[st.index] == node, axis=1)]:
            slot = int(np.flatnonzero(st.nodes[e] == node)[0])  # corners come first
            u = full[st.block.dofs[e]]
            gauss = (st.block.resultant_operator[e] @ u).reshape(st.n_points, 6, -1)
            total += np.einsum("g,gac->ac", st.extrapolate[slot], gauss)[_TO_MODEL]
            count += 1
            strength = min(strength, st.strength[int(e)])
    if count == 0:
        return None
    return total / count, np.eye(3), strength


# ------------------------------------------------------------------------ all
def deck_node_stresses(disc, node_indices: np.ndarray, full: np.ndarray) -> list[NodeStress]:
    """Stress of displacement columns at output grids of a deck family.

    Parameters
    ----------
    disc : DeckFamily
    node_indices : (p,) int
        Grid indices (the model's node order).
    full : (6n, c)
        Displacement columns on every grid DOF, basic components (``T u_r``).

    Returns
    -------
    list of NodeStress
        ``beam`` (values (p_b, 6, c): N, Q2, Q3, T, M2, M3; section (p_b, 6)), ``shell``
        ((p_s, 12, c): top then bottom s11 … s12), ``solid`` ((p_v, 6, c)) and ``none``
        entries, each where there are such grids.
    """
    wanted = np.asarray(node_indices, dtype=np.int64).reshape(-1)
    deck = disc.deck
    lines = _line_types(disc)
    shells = [
        _ShellType(disc, name, b, wanted)
        for name in SHELL_CARDS
        for b in disc.blocks
        if b.family == "shell" and b.group == name
    ]
    solids = [_SolidType(disc, b, wanted) for b in disc.blocks if b.family == "solid"]
    found = {
        k: ([], [], [], [], []) for k in (STRESS_KIND_BEAM, STRESS_KIND_SHELL, STRESS_KIND_SOLID)
    }
    missing, smeared = [], []
    for node in wanted:
        node = int(node)
        hit = None
        for line in lines:
            result = _beam_at(line, deck, node, full)
            if result is not None:
                values, axes, section, strength = result
                hit = (STRESS_KIND_BEAM, values, axes, section, strength)
                break
        if hit is None:
            result = _shell_at(shells, node, full)
            if isinstance(result, str):  # SMEARED
                smeared.append(node)
                continue
            if result is not None:
                hit = (STRESS_KIND_SHELL, result[0], result[1], None, result[2])
        if hit is None:
            result = _solid_at(solids, node, full)
            if result is not None:
                hit = (STRESS_KIND_SOLID, result[0], result[1], None, result[2])
        if hit is None:
            missing.append(node)
            continue
        kind, values, axes, section, strength = hit
        nodes_, values_, strength_, sections_, axes_ = found[kind]
        nodes_.append(node)
        values_.append(values)
        strength_.append(strength if np.isfinite(strength) else np.nan)
        axes_.append(axes)
        if section is not None:
            sections_.append(section)
    out = []
    for kind, (nodes_, values_, strength_, sections_, axes_) in found.items():
        if not nodes_:
            continue
        p = len(nodes_)
        out.append(
            NodeStress(
                kind,
                np.array(nodes_, dtype=np.int64),
                np.array(values_),
                np.array(strength_, dtype=float),
                np.array(sections_) if sections_ else np.zeros((p, 0)),
                np.array(axes_),
            )
        )
    reasons = []
    if missing:
        reasons.append(
            (
                missing,
                "no line, shell or solid element at the grid (a mass, spring or rigid "
                "element alone): no stress is formed there",
            )
        )
    if smeared:
        reasons.append(
            (
                smeared,
                "the shells at the grid are PCOMP laminates with LAM = SMEAR or SMCORE: the "
                "plies' stacking is not modelled, so no ply is at a face and no face stress "
                "is formed there",
            )
        )
    if reasons:  # one kind-none entry (the model stores one group per kind)
        nodes = [n for group, _ in reasons for n in group]
        if len(reasons) == 1:
            reason = reasons[0][1]
        else:
            reason = "; ".join(
                f"grids {', '.join(str(int(n)) for n in group)}: {why}" for group, why in reasons
            )
        out.append(NodeStress.none(nodes, full.shape[1], reason))
    return out
