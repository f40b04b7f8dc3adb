"""CQUAD4 and CTRIA3 cards with PSHELL or PCOMP as Mindlin shells
(:mod:`flexbody.preprocess.structural.mindlin_shell`), CQUAD8 and CTRIA6 as quadratic ones
(:mod:`flexbody.preprocess.structural.quadratic_shell`).

Materials MAT1, MAT8 (orthotropic) and MAT2 (anisotropic) as plane-stress matrices ``Q``
in their own axes, turned into element axes by the element's material angle θ (its THETA,
or the projection of its MCID's first axis — a cylindrical/spherical MCID's ``e_r`` at the
element's centroid — measured from G1 → G2 about the normal) —
:mod:`.laminate` derives ``Q̄ = Tᵀ Q T`` and ``Ḡ = Rᵀ G R``.  About the grids' plane
(``z0`` the element's ZOFFS, the height of the shell's middle surface above the grids):

- **PSHELL** (T, MID1, MID2 with 12I/T³, MID3 with TS/T, MID4, NSM): about the middle
  surface ``A = T Q̄₁``, ``B₀ = T² Q̄₄`` (MID4), ``D₀ = (12I/T³) T³/12 Q̄₂``,
  ``D_s = (TS/T) T Ḡ₃``; the offset moves the reference (``ε_mid = ε + z0 κ``):
  ``B = B₀ + z0 A``, ``D = D₀ + 2 z0 B₀ + z0² A``.  No MID2: a membrane (no bending, no
  shear); no MID3 (or a MAT8 MID3 without G1Z, G2Z): no shear flexibility (Kirchhoff),
  modelled by ``D_s = 10⁴ × 5/6 T G`` (G the in-plane shear modulus Q₆₆ of MID2; MITC
  elements do not lock, so the stiff shear is the thin-plate limit).
- **PCOMP** (plies of MAT1/MAT8/MAT2, each at its THETA on top of the element's angle),
  bottom at ``Z0 + z0`` (Z0 default −T/2), ``LAM = SYM`` mirrored: classical laminate
  theory ``A, B, D`` and the laminate transverse shear of :mod:`.laminate` (the
  equilibrium shear stress of cylindrical bending per direction; ``5/6 T G`` for one
  material); plies without transverse shear moduli: Kirchhoff as above.
  ``LAM = MEM`` (membrane only), ``SMEAR`` (stacking ignored: ``D = A T²/12``, no
  coupling, Kirchhoff shear) and ``SMCORE`` (faces smeared around the last, core ply:
  :func:`.laminate.smcore_plies`) as NASTRAN defines them; ``BEND`` is refused (no
  membrane, which the MITC shells need).
- **Mass** per area ``ρ T + NSM`` (× WTMASS; PSHELL: MID1's ρ; PCOMP: ``Σ ρ_k t_k``),
  lumped (CQUAD4/CTRIA3) or consistent with the section's rotary inertia (CQUAD8/CTRIA6:
  PSHELL ``ρ T³/12``, PCOMP ``Σ ρ_k ∫ (ζ − ζ_m)² dζ``; NSM none), at the middle surface
  (PCOMP: the plies' centre of mass).
- **Drilling** ``γ_d = 10⁻⁶ K6ROT A₆₆`` (``= 10⁻⁶ K6ROT G T`` for MAT1; K6ROT default 100).
- Corner thicknesses T1–T4 differing from the property's T are refused (CQUAD4/CTRIA3);
  CQUAD8/CTRIA6 take their mean (blank corners count as T; TFLAG = 1: multiples of T).
- CQUAD8/CTRIA6: a blank (or 0) midside grid is its edge's midpoint (the edge moves
  straight); none at all is refused (use CQUAD4/CTRIA3), and so is an element with a grid
  more than :data:`~..structural.quadratic_shell.MAX_WARP` √area off its mean plane (the
  elements are flat).
"""

from __future__ import annotations

import copy

import numpy as np

from ..structural.elements import ElementBlock
from ..structural.mindlin_shell import ShellElements, shell_block
from ..structural.quadratic_shell import (
    MAX_WARP,
    QuadraticShellElements,
    quadratic_shell_block,
    warp_ratio,
)
from .frames import GridGeometry
from .laminate import (
    Ply,
    ShellMaterial,
    laminate,
    mat1_shell_material,
    mat2_shell_material,
    mat8_shell_material,
    rotate_plane_stress,
    rotate_transverse_shear,
    smcore_plies,
)
from .reader import Deck
from .sections import material

__all__ = [
    "KIRCHHOFF_SHEAR_FACTOR",
    "QUADRATIC_SHELL_CARDS",
    "SHELL_CARDS",
    "section_arrays",
    "shell_blocks",
    "shell_material",
]

#: The shell cards built, linear (MITC4/MITC3) and quadratic (:mod:`..structural.quadratic_shell`).
SHELL_CARDS = ("CQUAD4", "CTRIA3", "CQUAD8", "CTRIA6")
QUADRATIC_SHELL_CARDS = ("CQUAD8", "CTRIA6")
_NODE_COUNT = {"CQUAD4": 4, "CTRIA3": 3, "CQUAD8": 8, "CTRIA6": 6}
_CORNER_COUNT = {"CQUAD4": 4, "CTRIA3": 3, "CQUAD8": 4, "CTRIA6": 3}
_EDGE_CORNERS = {"CQUAD8": ((0, 1), (1, 2), (2, 3), (3, 0)), "CTRIA6": ((0, 1), (1, 2), (2, 0))}
_BLANK_TRANSVERSE_SHEAR = 1e8  # pyNastran's value of a blank MAT8 G1Z/G2Z
#: Shear stiffness of a shell without MID3, in units of 5/6 T G: the thin-plate limit.
KIRCHHOFF_SHEAR_FACTOR = 1e4


def shell_material(
    deck: Deck, mid, used_by: tuple[str, int], wtmass: float, *, transverse: bool = False
) -> ShellMaterial:
    """The MAT1, MAT8 or MAT2 ``mid`` of a shell property (``transverse``: as a MID3).

    Raises
    ------
    InputError
        A missing material, another kind (MAT9 …), or constants that define no material.
    """
    card = deck.model.materials.get(int(mid)) if mid is not None else None
    name = type(card).__name__ if card is not None else None
    if name in (None, "MAT1"):
        m = material(deck, mid, used_by, wtmass)
        return mat1_shell_material(
            m.mid, m.youngs_modulus, m.poisson_ratio, m.shear_modulus, m.density
        )
    rho = float(card.rho or 0.0) * wtmass
    if rho < 0:
        raise deck.refuse(name, mid, f"RHO = {card.rho} is negative")
    try:
        if name == "MAT8":
            return mat8_shell_material(
                int(mid),
                float(card.e11 or 0.0),
                float(card.e22 or 0.0),
                float(card.nu12 or 0.0),
                float(card.g12 or 0.0),
                None if card.g1z == _BLANK_TRANSVERSE_SHEAR else card.g1z,
                None if card.g2z == _BLANK_TRANSVERSE_SHEAR else card.g2z,
                rho,
            )
        if name == "MAT2":
            g = [card.G11, card.G12, card.G13, card.G22, card.G23, card.G33]
            return mat2_shell_material(int(mid), g, rho, transverse=transverse)
    except ValueError as exc:
        raise deck.refuse(name, mid, str(exc)) from None
    raise deck.refuse(
        *used_by, f"refers to {name} {mid}; a shell takes MAT1, MAT8 or MAT2 materials"
    )


def _kirchhoff_shear(thickness: float, in_plane_shear: float) -> np.ndarray:
    return KIRCHHOFF_SHEAR_FACTOR * (5 / 6) * thickness * in_plane_shear * np.eye(2)


def _pshell(deck: Deck, card, wtmass: float, k6rot: float, z0: float, theta: float) -> dict:
    here = ("PSHELL", card.pid)
    t = float(card.t or 0.0)
    if not t > 0:
        raise deck.refuse(*here, f"T = {card.t}: the thickness must be > 0")
    if card.mid1 is None:
        raise deck.refuse(*here, "no MID1 (membrane material): not supported")
    m1 = shell_material(deck, card.mid1, here, wtmass)
    a = t * rotate_plane_stress(m1.plane_stress, theta)
    b0 = np.zeros((3, 3))
    d0 = np.zeros((3, 3))
    shear = np.zeros((2, 2))
    if card.mid4 is not None:
        if card.mid2 is None:
            raise deck.refuse(*here, "MID4 (membrane–bending coupling) needs MID2")
        m4 = shell_material(deck, card.mid4, here, wtmass)
        b0 = t**2 * rotate_plane_stress(m4.plane_stress, theta)
    if card.mid2 is not None:
        if int(card.mid2) < 0:
            raise deck.refuse(*here, "MID2 = −1 (plane strain) is not supported")
        m2 = shell_material(deck, card.mid2, here, wtmass)
        ratio = 1.0 if card.twelveIt3 is None else float(card.twelveIt3)
        d0 = ratio * t**3 / 12 * rotate_plane_stress(m2.plane_stress, theta)
        m3 = None
        if card.mid3 is not None:
            m3 = shell_material(deck, card.mid3, here, wtmass, transverse=True)
        if m3 is not None and m3.transverse_shear is not None:
            tst = 0.833333 if card.tst is None else float(card.tst)
            shear = tst * t * rotate_transverse_shear(m3.transverse_shear, theta)
        else:
            shear = _kirchhoff_shear(t, m2.plane_stress[2, 2])
    return {
        "A": a,
        "B": b0 + z0 * a,
        "D": d0 + 2 * z0 * b0 + z0**2 * a,
        "S": shear,
        "drill": 1e-6 * k6rot * a[2, 2],
        "mu": m1.density * t + float(card.nsm or 0.0) * wtmass,
        "zm": z0,
        "rot": m1.density * t**3 / 12,
    }


def _pcomp(deck: Deck, card, wtmass: float, k6rot: float, z0: float, theta: float) -> dict:
    here = ("PCOMP", card.pid)
    mids = [int(m) for m in card.mids]
    thick = [float(t) for t in card.thicknesses]
    angles = [float(a or 0.0) for a in card.thetas]
    lam = (card.lam or "").strip().upper()
    if lam == "SYM":
        mids, thick, angles = mids + mids[::-1], thick + thick[::-1], angles + angles[::-1]
    elif lam == "BEND":
        raise deck.refuse(
            *here,
            "LAM = BEND (bending only) is not supported: the shell elements need a membrane "
            "(as a PSHELL without MID1)",
        )
    elif lam not in ("", "MEM", "SMEAR", "SMCORE"):
        raise deck.refuse(*here, f"LAM = {lam}: only blank, SYM, MEM, SMEAR, SMCORE are supported")
    if not thick or min(thick) <= 0:
        raise deck.refuse(*here, "ply thicknesses must be > 0")
    materials = {m: shell_material(deck, m, here, wtmass) for m in sorted(set(mids))}
    plies = [
        Ply(materials[m], theta + np.radians(a), t)
        for m, t, a in zip(mids, thick, angles, strict=True)
    ]
    total = sum(thick)
    bottom = (-total / 2 if card.z0 is None else float(card.z0)) + z0
    if lam == "SMCORE":
        if len(plies) < 2:
            raise deck.refuse(*here, "LAM = SMCORE needs face plies and a last (core) ply")
        plies = smcore_plies(plies)
    lam_ = laminate(plies, bottom)
    shear = lam_.shear
    if shear is None:
        shear = _kirchhoff_shear(total, lam_.membrane[2, 2] / total)
    entry = {
        "A": lam_.membrane,
        "B": lam_.coupling,
        "D": lam_.bending,
        "S": shear,
        "drill": 1e-6 * k6rot * lam_.membrane[2, 2],
        "mu": lam_.mass_per_area + float(card.nsm or 0.0) * wtmass,
        "zm": lam_.mass_plane,
        "rot": _ply_rotary_inertia(plies, bottom, lam_.mass_plane),
    }
    if lam in ("MEM", "SMEAR"):
        entry.update(_derived_pshell(lam, lam_, bottom + total / 2, k6rot))
    return entry


def _derived_pshell(lam: str, lam_, middle: float, k6rot: float) -> dict:
    """NASTRAN's equivalent PSHELL of LAM = MEM or SMEAR, about the plies' middle at
    height ``middle`` above the grids (moved there as a PSHELL's ZOFFS:
    ``B = B₀ + z A``, ``D = D₀ + 2 z B₀ + z² A``, here with ``B₀ = 0``).

    - MEM: membrane only (MID1): ``A`` of the plies, no bending, no transverse shear.
    - SMEAR: stacking ignored, MID1 = MID2 = the smeared material ``A/T``:
      ``D₀ = A T²/12``, no coupling, no transverse shear flexibility (no MID3: Kirchhoff).
    """
    t = lam_.thickness
    a = lam_.membrane
    if lam == "MEM":
        d0, shear = np.zeros((3, 3)), np.zeros((2, 2))
    else:
        d0, shear = a * t**2 / 12, _kirchhoff_shear(t, a[2, 2] / t)
    return {
        "A": a,
        "B": middle * a,
        "D": d0 + middle**2 * a,
        "S": shear,
        "drill": 1e-6 * k6rot * a[2, 2],
    }


def _ply_rotary_inertia(plies: list[Ply], bottom: float, plane: float) -> float:
    """``∫ ρ (ζ − ζ_m)² dζ = Σ ρ_k ((z_k − ζ_m)³ − (z_{k−1} − ζ_m)³)/3`` [mass] per area."""
    total, z = 0.0, bottom
    for ply in plies:
        lo, z = z - plane, z + ply.thickness
        total += ply.material.density * ((z - plane) ** 3 - lo**3) / 3
    return total


def _material_angle(deck: Deck, grids: GridGeometry, name: str, c, x: np.ndarray) -> float:
    """The element's material angle [rad] from G1 → G2 about its normal (THETA or MCID)."""
    value = getattr(c, "theta_mcid", None)
    if value is None:
        return 0.0
    if isinstance(value, float):
        return float(np.radians(value))
    frame = grids.frames.get(int(value))
    if frame is None:
        raise deck.refuse(
            name, c.eid, f"MCID = {value}: the deck defines no coordinate system {value}"
        )
    if len(x) == 4:
        normal = np.cross(x[2] - x[0], x[3] - x[1])
    else:
        normal = np.cross(x[1] - x[0], x[2] - x[0])
    ez = normal / np.linalg.norm(normal)
    ex = x[1] - x[0] - np.dot(x[1] - x[0], ez) * ez
    ex /= np.linalg.norm(ex)
    ey = np.cross(ez, ex)
    # the frame's first axis (a cylindrical/spherical frame's e_r at the element's centroid)
    first = frame.basis_at(np.mean(x, axis=0)[None])[0][:, 0]
    m = first - np.dot(first, ez) * ez
    if np.linalg.norm(m) < 1e-6:
        raise deck.refuse(
            name, c.eid, f"MCID = {value}: its x axis is normal to the element (no projection)"
        )
    return float(np.arctan2(np.dot(m, ey), np.dot(m, ex)))


def _corner_thickness(deck: Deck, name: str, c, k: int, entry: dict) -> float | None:
    """The element's thickness from its corner fields T1.. (None: the property's).

    CQUAD4/CTRIA3: corner thicknesses that differ from the PSHELL's T are refused.  CQUAD8/
    CTRIA6: their mean (blank corners count as T), TFLAG = 1 making them multiples of T.
    A PCOMP's thickness is its plies' (corner values not read, as for CQUAD4).
    """
    corners = [getattr(c, f"T{j + 1}", None) for j in range(4 if k in (4, 8) else 3)]
    thickness = entry.get("T")
    if all(t is None for t in corners):
        return None
    scale = 1.0 if int(c.tflag or 0) != 1 else (thickness if thickness is not None else np.nan)
    values = [float(t) * scale for t in corners if t is not None]
    if thickness is None:  # PCOMP: the plies' thickness (corner values not read)
        return None
    if name in QUADRATIC_SHELL_CARDS:
        full = [thickness if t is None else float(t) * scale for t in corners]
        if min(full) <= 0:
            raise deck.refuse(name, c.eid, f"corner thicknesses {full}: must be > 0")
        mean = float(np.mean(full))
        return None if abs(mean - thickness) <= 1e-12 * thickness else mean
    if any(abs(v - thickness) > 1e-9 * thickness for v in values):
        raise deck.refuse(
            name, c.eid, f"corner thicknesses {values} differ from T = {thickness}: not supported"
        )
    return None


def _property_entry(
    deck: Deck,
    name: str,
    c,
    wtmass: float,
    k6rot: float,
    z0: float,
    theta: float,
    thickness: float | None = None,
) -> dict:
    """The constitutive dict of an element's PSHELL/PCOMP (``thickness``: a PSHELL's T
    replaced, for CQUAD8/CTRIA6 corner thicknesses)."""
    prop = deck.model.properties.get(int(c.pid))
    if prop is None:
        raise deck.refuse(
            name, c.eid, f"refers to property {c.pid}, which the deck does not define"
        )
    kind = type(prop).__name__
    if kind == "PSHELL":
        if thickness is not None:
            prop = copy.copy(prop)
            prop.t = thickness
        entry = _pshell(deck, prop, wtmass, k6rot, z0, theta)
        entry["T"] = float(prop.t)
        return entry
    if kind == "PCOMP":
        return _pcomp(deck, prop, wtmass, k6rot, z0, theta)
    raise deck.refuse(name, c.eid, f"refers to {kind} {c.pid}; a shell takes PSHELL or PCOMP")


def section_arrays(rows: list[dict]) -> dict[str, np.ndarray]:
    """The per-element section arrays of the shell element families from the property
    entries ``rows`` (:func:`_property_entry`), keyed as their element tables take them:
    ``membrane`` (A), ``coupling`` (B), ``bending`` (D), ``shear`` (S), ``drilling``,
    ``mass_per_area`` (μ) and ``mass_plane`` (z_m), each stacked over the elements."""
    keys = {
        "membrane": "A",
        "coupling": "B",
        "bending": "D",
        "shear": "S",
        "drilling": "drill",
        "mass_per_area": "mu",
        "mass_plane": "zm",
    }
    return {field: np.array([r[key] for r in rows]) for field, key in keys.items()}


def shell_blocks(
    deck: Deck, grids: GridGeometry, origin: np.ndarray, wtmass: float, k6rot: float
) -> list[ElementBlock]:
    """One shell block per CQUAD4/CTRIA3/CQUAD8/CTRIA6 card type present.

    Raises
    ------
    InputError
        Missing grids, properties or materials; unsupported property features; degenerate
        or strongly curved elements.
    """
    blocks = []
    positions = grids.positions - origin
    cache: dict[tuple, dict] = {}
    for name in SHELL_CARDS:
        cards = [e for e in deck.model.elements.values() if type(e).__name__ == name]
        if not cards:
            continue
        k = _NODE_COUNT[name]
        corners = _CORNER_COUNT[name]
        rows = []
        nodes = np.zeros((len(cards), k), dtype=int)
        blank = np.zeros((len(cards), k), dtype=bool)
        for i, c in enumerate(cards):
            for j, nid in enumerate(c.nodes):
                if j >= corners and (nid is None or int(nid) == 0):
                    blank[i, j] = True  # a left-out midside grid: the edge's midpoint
                    continue
                if nid is None or int(nid) not in grids.index:
                    raise deck.refuse(
                        name, c.eid, f"refers to GRID {nid}, which the deck does not define"
                    )
                nodes[i, j] = grids.index[int(nid)]
            if name in QUADRATIC_SHELL_CARDS and blank[i, corners:].all():
                linear = "CQUAD4" if name == "CQUAD8" else "CTRIA3"
                raise deck.refuse(
                    name,
                    c.eid,
                    "no midside grid: a linear field with the quadratic element's shear "
                    f"tying would lock in bending (use {linear})",
                )
            given = nodes[i][~blank[i]]
            if len(set(given)) < given.size:
                raise deck.refuse(name, c.eid, "repeats a grid (a degenerate element)")
            for j in np.flatnonzero(blank[i]):  # for the checks below: the midpoint's grid
                a, b = _EDGE_CORNERS[name][j - corners]
                nodes[i, j] = nodes[i, b]
            z0 = float(c.zoffset or 0.0)
            theta = _material_angle(deck, grids, name, c, grids.positions[nodes[i][:corners]])
            key = (int(c.pid), z0, round(theta, 12))
            if key not in cache:
                cache[key] = _property_entry(deck, name, c, wtmass, k6rot, z0, theta)
            entry = cache[key]
            thickness = _corner_thickness(deck, name, c, k, entry)
            if thickness is not None:
                key = (*key, thickness)
                if key not in cache:
                    cache[key] = _property_entry(deck, name, c, wtmass, k6rot, z0, theta, thickness)
                entry = cache[key]
            rows.append(entry)
        common = {
            "label": name,
            "element_ids": np.array([int(c.eid) for c in cards]),
            "nodes": nodes,
            "positions": positions[nodes],
            **section_arrays(rows),
        }
        if name not in QUADRATIC_SHELL_CARDS:
            blocks.append(shell_block(ShellElements(**common)))
            continue
        at = positions[nodes]
        mid = 0.5 * (
            at[:, [a for a, _ in _EDGE_CORNERS[name]]] + at[:, [b for _, b in _EDGE_CORNERS[name]]]
        )
        at[:, corners:] = np.where(blank[:, corners:, None], mid, at[:, corners:])
        ratio = warp_ratio(at)
        bad = np.flatnonzero(ratio > MAX_WARP)
        if bad.size:
            c = cards[int(bad[0])]
            raise deck.refuse(
                name,
                c.eid,
                f"strongly curved: a grid is {ratio[bad[0]]:.3g} √area off the element's "
                f"mean plane (> {MAX_WARP}; the element is flat): use smaller elements",
            )
        common["positions"] = at
        blocks.append(
            quadratic_shell_block(
                QuadraticShellElements(
                    **common,
                    rotary_inertia=np.array([r["rot"] for r in rows]),
                    blank=blank if blank.any() else None,
                )
            )
        )
    return blocks
