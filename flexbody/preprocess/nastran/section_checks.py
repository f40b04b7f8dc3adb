"""The section and thickness plausibility of :mod:`flexbody.preprocess.section_checks` for
a NASTRAN deck: per property card, the elements that use it are one group.

Each property is judged against the member or surface it is part of: every grid
connected to its elements through elements of the same kind (line or shell), so that a
stick model's per-segment PBARs meet the whole stick's length, not one segment's.

- PBAR, PBARL, PBEAM, PBEAML (CBAR, CBEAM): L/r < 2, √A > L and Iy + Iz ≪ A²/(2π), with
  L the member's extent (a tapered section's end-A station).  Not the
  Euler–Bernoulli shear check: a PBAR without K1, K2 is NASTRAN's own choice of theory.
- PROD, PTUBE (CROD, CTUBE): √A > L (a rod has no I).  CONROD carries its own A and is
  not checked.
- PSHELL, PCOMP (CQUAD4, CTRIA3, CQUAD8, CTRIA6): t > b, with b the smaller in-plane
  size of the surface (the deck's shells are shear-deformable, so not the
  thin-shell check).

The deck's unit system is not known here, so a failed check asks that the values be in
the grids' length unit rather than naming a slip.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from ..section_checks import (
    beam_problems,
    group_extent,
    in_plane_size,
    shell_problems,
    warning_line,
)
from .frames import GridGeometry
from .reader import Deck
from .sections import line_section

__all__ = ["deck_section_warnings", "warn_implausible_deck_sections"]

_LINE_WITH_PROPERTY = ("CBAR", "CBEAM", "CROD", "CTUBE")
_SHELLS = ("CQUAD4", "CTRIA3", "CQUAD8", "CTRIA6")


def _grouped(deck: Deck, names: tuple[str, ...]) -> dict[int, tuple[str, list]]:
    """Property id → (element card name, its elements), for elements of ``names``."""
    out: dict[int, tuple[str, list]] = {}
    for element in deck.model.elements.values():
        name = type(element).__name__
        if name in names and getattr(element, "pid", None) is not None:
            out.setdefault(int(element.pid), (name, []))[1].append(element)
    return out


def _grid_indices(grids: GridGeometry, element) -> list[int]:
    return [
        grids.index[int(n)]
        for n in element.nodes
        if n is not None and int(n) != 0 and int(n) in grids.index
    ]


def _member_points(grids: GridGeometry, groups: dict[int, tuple[str, list]]) -> dict:
    """Property id → positions of every grid connected to its elements through elements
    of ``groups`` (the member or surface the property is part of: a stick model's
    per-segment properties are judged against the whole stick, not one segment)."""
    n = grids.positions.shape[0]
    rows, cols = [], []
    for _, elements in groups.values():
        for element in elements:
            ids = _grid_indices(grids, element)
            rows += ids[:-1]
            cols += ids[1:]
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, label = csgraph.connected_components(graph, directed=False)
    out = {}
    for pid, (_, elements) in groups.items():
        own = {label[i] for e in elements for i in _grid_indices(grids, e)}
        out[pid] = grids.positions[np.isin(label, list(own))]
    return out


def _shell_thickness(prop) -> float | None:
    kind = type(prop).__name__
    if kind == "PSHELL":
        return float(prop.t) if prop.t else None
    if kind == "PCOMP":  # the plies, mirrored for LAM = SYM (pyNastran's Thickness)
        return float(prop.Thickness())
    return None


def deck_section_warnings(deck: Deck, grids: GridGeometry) -> list[str]:
    """One line per property card whose section or thickness is implausible.

    Parameters
    ----------
    deck : Deck
        A deck whose element blocks were built (its properties are valid).
    grids : GridGeometry
        Its grids in basic.

    Returns
    -------
    list of str
        ``file:line: CARD id (n ELEMENT): <problems>; <what to check>``; empty when every
        property passes.
    """
    lines = []
    lines_by_pid = _grouped(deck, _LINE_WITH_PROPERTY)
    members = _member_points(grids, lines_by_pid)
    for pid, (name, elements) in sorted(lines_by_pid.items()):
        prop = deck.model.properties.get(pid)
        extent = group_extent(members[pid])
        if prop is None or not extent > 0:
            continue
        kind = type(prop).__name__
        sec = line_section(deck, pid, (name, int(elements[0].eid)), 1.0)

        def check(scale: float, sec=sec, extent=extent) -> list[str]:
            return beam_problems(
                extent,
                sec.area,
                (sec.i1, sec.i2),
                bending=sec.bending,
                scale=scale,
                of="the member's",
            )

        label = f"{deck.where(kind, pid)}: {kind} {pid} ({len(elements)} {name})"
        line = warning_line(label, check, None, "the section (A, I1, I2, J or the dimensions)", "")
        if line:
            lines.append(line)
    shells_by_pid = _grouped(deck, _SHELLS)
    surfaces = _member_points(grids, shells_by_pid)
    for pid, (name, elements) in sorted(shells_by_pid.items()):
        prop = deck.model.properties.get(pid)
        size = in_plane_size(surfaces[pid])
        thickness = _shell_thickness(prop) if prop is not None else None
        if thickness is None or not size > 0:
            continue
        kind = type(prop).__name__

        def check(scale: float, t=thickness, b=size) -> list[str]:
            return shell_problems(b, t, thin=False, scale=scale, of="the surface's")

        label = f"{deck.where(kind, pid)}: {kind} {pid} ({len(elements)} {name})"
        line = warning_line(label, check, None, "the thickness", "")
        if line:
            lines.append(line)
    return lines


def warn_implausible_deck_sections(deck: Deck, grids: GridGeometry) -> None:
    """:func:`warnings.warn` each line of :func:`deck_section_warnings`."""
    for line in deck_section_warnings(deck, grids):
        warnings.warn(line, UserWarning, stacklevel=2)
