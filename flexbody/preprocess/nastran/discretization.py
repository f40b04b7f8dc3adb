"""The deck family: a NASTRAN deck behind the
:class:`flexbody.preprocess.discretization.Discretization` interface.

The deck's elements become the project's element blocks (:mod:`.line_cards`,
:mod:`.point_cards`; :mod:`flexbody.preprocess.structural`), assembled unconstrained on the
basic DOFs of every grid (6 per grid, node-major, positions relative to O); the
displacement frames, SPCs, the clamp, rigid elements and AUTOSPC are one transformation
``u = T u_r`` (:mod:`.constraints`, :mod:`.supports`), and the reduced problem is
``K_r = Tᵀ K T``, ``M_r = Tᵀ M T``, ``f_r = Tᵀ f`` (virtual work on the constrained
motions), solved on ONE SuperLU factorization of ``K_r`` (the structural back-end).
S⁽ᵏ⁾, the invariants and the mode shapes are the blocks' own, on ``T d`` and ``T Φ``.
The stresses at output grids are the blocks' too (:mod:`.deck_stress`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from flexbody.core.errors import InputError
from flexbody.core.model import N_LOAD_SETS, STATUS_NO_ROTARY, STATUS_ROTARY_NEGLECTED

from ..structural import geometric_stiffness, invariants, loads, modes
from ..structural.assembly import assemble_blocks
from ..structural.elements import DOFS_PER_NODE, ElementBlock
from .constraints import (
    refuse_held_dependents,
    rigid_equations,
    substitute_chains,
    transformation,
)
from .deck_stress import deck_node_stresses
from .frames import GridGeometry, resolve_grids
from .line_cards import LINE_CARDS, line_blocks
from .point_cards import GROUNDED_SPRINGS, POINT_CARDS, mass_blocks, spring_blocks
from .reader import SKIPPED_CARDS, Deck
from .section_checks import warn_implausible_deck_sections
from .shell_cards import SHELL_CARDS, shell_blocks
from .solid_cards import SOLID_CARDS, solid_blocks
from .supports import autospc, free_rigid_motions, holding

__all__ = ["DeckFamily", "DeckSettings", "deck_settings"]

#: Element cards the family builds (the others are refused by the reader).
ELEMENT_CARDS = LINE_CARDS + SHELL_CARDS + SOLID_CARDS + POINT_CARDS


@dataclass(frozen=True)
class DeckSettings:
    """The PARAMs that change the model.

    Attributes
    ----------
    wtmass : float
        Every mass × WTMASS (default 1).
    coupled_mass : bool
        PARAM COUPMASS > 0: consistent element masses (default lumped).
    k6rot : float
        Shell normal-rotation stiffness factor (default 100).
    autospc : bool
        PARAM AUTOSPC (default YES).
    """

    wtmass: float = 1.0
    coupled_mass: bool = False
    k6rot: float = 100.0
    autospc: bool = True


def deck_settings(deck: Deck) -> DeckSettings:
    """The model PARAMs of a deck.

    Raises
    ------
    InputError
        WTMASS ≤ 0, K6ROT < 0, an AUTOSPC that is neither YES nor NO.
    """
    wtmass = float(deck.param("WTMASS", 1.0))
    if not wtmass > 0:
        raise deck.refuse("PARAM", "WTMASS", f"= {wtmass:g}: the mass scale must be > 0")
    k6rot = float(deck.param("K6ROT", 100.0))
    if k6rot < 0:
        raise deck.refuse("PARAM", "K6ROT", f"= {k6rot:g} must be ≥ 0")
    written = str(deck.param("AUTOSPC", "YES")).strip().upper()
    auto = {"Y": "YES", "N": "NO"}.get(written, written)  # Y/N: MYSTRAN's spelling
    if auto not in ("YES", "NO"):
        raise deck.refuse("PARAM", "AUTOSPC", f"= {auto!r}: YES or NO (or Y, N)")
    coupmass = float(deck.param("COUPMASS", -1))
    return DeckSettings(wtmass, coupmass > 0, k6rot, auto == "YES")


def _located(deck: Deck, build: Callable[[], list[ElementBlock]]) -> list[ElementBlock]:
    """``build()``, with the card's ``file:line`` put before an element family's refusal
    (the families name the card and its id, ``"CHEXA 7: degenerate ..."``)."""
    try:
        return build()
    except InputError as exc:
        text = str(exc)
        head = text.split(":", 1)[0].split()
        if len(head) == 2 and head[0].isalpha() and head[1].lstrip("-").isdigit():
            raise InputError(f"{deck.where(head[0], head[1])}: {text}") from None
        raise


def _element_blocks(deck: Deck, grids: GridGeometry, origin, settings, notes) -> list[ElementBlock]:
    blocks = _located(
        deck, lambda: line_blocks(deck, grids, origin, settings.wtmass, settings.coupled_mass)
    )
    blocks += _located(
        deck, lambda: shell_blocks(deck, grids, origin, settings.wtmass, settings.k6rot)
    )
    blocks += _located(deck, lambda: solid_blocks(deck, grids, origin, settings.wtmass))
    blocks += mass_blocks(deck, grids, origin, settings.wtmass)
    blocks += _located(deck, lambda: spring_blocks(deck, grids, origin, notes))
    present = {type(e).__name__ for e in deck.model.elements.values()}
    unknown = sorted(present - set(ELEMENT_CARDS) - SKIPPED_CARDS)
    if unknown:
        name = unknown[0]
        eid = next(e.eid for e in deck.model.elements.values() if type(e).__name__ == name)
        raise deck.refuse(
            name, eid, "this element is not built yet (docs/nastran.md lists the cards)"
        )
    if not any(b.family not in ("mass",) and b.stiffness.size for b in blocks):
        raise InputError(f"{deck.path.name}: the deck has no elastic element: nothing to build")
    warn_implausible_deck_sections(deck, grids)
    return blocks


class DeckFamily(modes.FactorizedOperators):
    """A NASTRAN deck as a body (the Discretization interface).

    Parameters
    ----------
    deck : Deck
    clamp_grid : int, optional
        Hold this grid's six components (and put O there) instead of the deck's SPC set.
    load_set_count : {12, 21}
        12: rotatory inertia neglected in the load sets (paper Eq. 42).
    free : bool
        Keep the deck's own constraints even where they leave rigid motion free (no O,
        no factorization, SUPORT holding nothing as in NASTRAN's SOL 103: for
        :func:`flexbody.preprocess.nastran.own_modes.deck_modes`).

    Raises
    ------
    InputError
        Every refusal of the deck's cards (name, id, line); rigid motion left free; a part
        that nothing holds; a singular stiffness.
    """

    family = "nastran"

    def __init__(
        self,
        deck: Deck,
        *,
        clamp_grid: int | None = None,
        load_set_count: int = 21,
        free: bool = False,
    ):
        self.deck = deck
        self.notes: list[str] = list(deck.notes)
        self.settings = deck_settings(deck)
        grids = resolve_grids(deck)
        self.grids = grids
        hold = holding(deck, grids, clamp_grid, suport_holds=not free)
        self.holding = hold
        self.notes += hold.notes
        origin = hold.origin
        positions = grids.positions - origin
        self.blocks = _element_blocks(deck, grids, origin, self.settings, self.notes)
        n = grids.ids.size
        self.system = assemble_blocks(self.blocks, n)
        eqs = rigid_equations(deck, grids, positions)
        refuse_held_dependents(
            deck, grids, hold.held, eqs, lambda node, comp: hold.source.get((node, comp), "an SPC")
        )
        dependent = substitute_chains(deck, eqs)
        state = transformation(grids, hold.held, dependent)
        k_full = self.system.stiffness
        k_r = state.transformation.T @ k_full @ state.transformation
        auto = autospc(deck, grids, k_r, state.retained, self.settings.autospc)
        if auto:
            held = hold.held.copy()
            for node, comp in auto:
                held[node, comp] = True
            state = transformation(grids, held, dependent)
            k_r = state.transformation.T @ k_full @ state.transformation
            self.notes.append(_autospc_note(grids, auto))
        if not free:
            loose = free_rigid_motions(
                grids, hold.origin, k_r, state.retained, hold.held, self._touched_grids(eqs)
            )
            if loose:
                raise InputError(
                    f"{deck.path.name}: the deck leaves rigid motion free ({'; '.join(loose)}) "
                    f"with {'no SPC' if not hold.held.any() else 'its constraints'}: the body "
                    "model needs O held (paper Sec. V step 1): give --clamp-grid N (or [clamp] "
                    "grid = N in a spec), or a SUPORT on one grid"
                )
        self.state = state
        self.transform = state.transformation.tocsr()
        self._k = sp.csc_matrix(0.5 * (k_r + k_r.T))
        m_r = self.transform.T @ self.system.mass @ self.transform
        self._m = sp.csc_matrix(0.5 * (m_r + m_r.T))
        if not free:
            self._check_held_parts(hold.held, eqs)
        self.node_coordinates = positions
        self.grid_ids = grids.ids
        self.origin = origin
        self.n_dofs = int(state.retained.shape[0])
        self.n_free = self.n_dofs
        self.n_clamped = int(hold.held.sum())
        # the clamp-share check (preprocess.clamp_share): grids whose translations the
        # deck's SPCs or the clamp grid hold (AUTOSPC's stiffness-less components not counted)
        self.n_nodes = int(positions.shape[0])
        self.n_clamped_nodes = int(np.asarray(hold.held)[:, :3].all(axis=1).sum())
        self.n_cells = int(sum(b.n_elements for b in self.blocks if b.family != "mass"))
        self.dofs_per_node = DOFS_PER_NODE
        self.constrained_node_dofs = np.flatnonzero(np.diff(self.transform.indptr) == 0)
        self.load_set_count = int(load_set_count)
        has_rotary = float(np.abs(self.system.quad_inertia).max(initial=0.0)) > 0
        self.exact_zero_sets = {
            k: (STATUS_ROTARY_NEGLECTED if k >= self.load_set_count else STATUS_NO_ROTARY)
            for k in range(12, N_LOAD_SETS)
            if k >= self.load_set_count or not has_rotary
        }
        self.unavailable_sets: dict[int, str] = {}
        n_dep = len(dependent)
        self.clamp_summary = (
            f"{hold.summary}; {len(auto)} components held by AUTOSPC, {n_dep} dependent on "
            f"rigid elements; {self.n_dofs} independent DOFs"
        )
        counts = {}
        for e in deck.model.elements.values():
            counts[type(e).__name__] = counts.get(type(e).__name__, 0) + 1
        for e in deck.model.masses.values():
            counts[type(e).__name__] = counts.get(type(e).__name__, 0) + 1
        for e in deck.model.rigid_elements.values():
            counts[type(e).__name__] = counts.get(type(e).__name__, 0) + 1
        self.metadata = {
            "element": ", ".join(f"{k} ×{v}" for k, v in sorted(counts.items())),
            "n_cells": int(self.n_cells),
            "n_dofs": int(self.n_dofs),
            "families": "nastran deck: " + ", ".join(sorted({b.family for b in self.blocks})),
            "deck": str(deck.path),
            "deck_origin_basic": ",".join(f"{v:.12g}" for v in origin),
            "load_set_count": int(self.load_set_count),
        }
        self._unit_loads = None
        self._factor = None if free else modes.factorize(self._k)

    # ----------------------------------------------------------------- checks
    def _touched_grids(self, eqs) -> np.ndarray:
        """(n,) bool: grids that an element with stiffness or a rigid element connects."""
        touched = np.zeros(self.grids.ids.size, dtype=bool)
        for b in self.blocks:
            if b.family != "mass":
                touched[np.unique(b.dofs // DOFS_PER_NODE)] = True
        for (node, _), masters in eqs.rows.items():
            touched[node] = True
            for (m_node, _), _c in masters:
                touched[m_node] = True
        return touched

    def _check_held_parts(self, held: np.ndarray, eqs) -> None:
        """Every connected part with stiffness must be held somewhere (else it floats)."""
        n = self.grids.ids.size
        rows, cols = [], []
        anchored = held.any(axis=1).copy()
        for b in self.blocks:
            if b.family == "mass":
                continue
            nodes = b.dofs // DOFS_PER_NODE
            if b.group == GROUNDED_SPRINGS:
                anchored[np.unique(nodes)] = True
            rows.append(np.repeat(nodes[:, :1], nodes.shape[1], axis=1).ravel())
            cols.append(nodes.ravel())
        for (node, _), masters in eqs.rows.items():
            for (m_node, _), _c in masters:
                rows.append(np.array([node]))
                cols.append(np.array([m_node]))
        graph = sp.coo_matrix(
            (np.ones(sum(r.size for r in rows)), (np.concatenate(rows), np.concatenate(cols))),
            shape=(n, n),
        )
        count, label = csgraph.connected_components(graph, directed=False)
        touched = np.zeros(n, dtype=bool)
        touched[np.concatenate(cols)] = True
        for part in range(count):
            members = np.flatnonzero((label == part) & touched)
            if members.size and not anchored[members].any():
                shown = ", ".join(str(int(g)) for g in self.grids.ids[members[:8]])
                more = f" and {members.size - 8} more" if members.size > 8 else ""
                raise InputError(
                    f"{self.deck.path.name}: the part made of GRIDs {shown}{more} is held by no "
                    "SPC, clamp or grounded spring and joined to nothing that is: it floats "
                    "(connect it, or hold it)"
                )

    # -------------------------------------------------------------- operators
    def _full(self, columns: np.ndarray) -> np.ndarray:
        return np.asarray(self.transform @ np.asarray(columns))

    def to_node_space(self, columns: np.ndarray) -> np.ndarray:
        """(6n, m) basic node DOFs from reduced columns."""
        return self._full(columns)

    def from_node_space(self, columns: np.ndarray) -> np.ndarray:
        """(n_dofs, m) from (6n, m) node-major basic columns: a field of the constrained
        space gives its reduced DOFs, any other column is a load and gives ``Tᵀ f``."""
        full = np.asarray(columns, dtype=float)
        gram = (self.transform.T @ self.transform).tocsc()
        picked = spla.spsolve(gram, self.transform.T @ full)
        picked = np.asarray(picked).reshape(self.n_dofs, -1)
        rebuilt = self._full(picked)
        scale = np.abs(full).max(axis=0) + 1e-300
        load = np.abs(rebuilt - full).max(axis=0) > 1e-9 * scale
        out = np.array(picked)
        if load.any():
            out[:, load] = np.asarray(self.transform.T @ full[:, load])
        return out

    def stiffness_times(self, columns: np.ndarray) -> np.ndarray:
        """``K_r @ columns``."""
        return np.asarray(self._k @ columns)

    def mass_times(self, columns: np.ndarray) -> np.ndarray:
        """``M_r @ columns`` (rotary inertia included)."""
        return np.asarray(self._m @ columns)

    def unit_loads(self) -> np.ndarray:
        """(n_dofs, 21): ``Tᵀ f`` of the blocks' unit loads (couple sets zero when 12)."""
        if self._unit_loads is None:
            full = loads.unit_load_vectors(self.system)
            full[:, self.load_set_count :] = 0.0
            self._unit_loads = np.asarray(self.transform.T @ full)
        return self._unit_loads

    def stress_at_nodes(self, node_indices: np.ndarray, columns: np.ndarray) -> list:
        """Beam resultants, shell surface stresses or solid stresses of reduced columns
        (n_dofs, m) at the grids (:func:`.deck_stress.deck_node_stresses`)."""
        return deck_node_stresses(self, node_indices, self._full(columns))

    def momentum_rows(self) -> np.ndarray:
        """(3, n_dofs): ``rows @ φ = ∫ φ dm``."""
        return -self.unit_loads()[:, :3].T

    # --------------------------------------------------------- per-basis terms
    def motion_stiffness(
        self, static: np.ndarray, modes_: np.ndarray, progress: Callable | None = None
    ) -> np.ndarray:
        """(m, ν, ν) from the element resultants of ``T d`` on ``T Φ``."""
        nu = modes_.shape[1]
        if static.shape[1] == 0:
            return np.zeros((0, nu, nu))
        return geometric_stiffness.motion_stiffness(
            self.blocks, self._full(static), self._full(modes_)
        )

    def invariants(self, modes_: np.ndarray):
        """m, c, J, C, Γ, D, E, g from the blocks' mass quadrature on ``T Φ``."""
        return invariants.structural_invariants(self.system, self._full(modes_))

    def mode_shapes(self, modes_: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(φ, ψ) at the grids (basic axes), each (n, 3, ν)."""
        per_node = self._full(modes_).reshape(self.grids.ids.size, DOFS_PER_NODE, modes_.shape[1])
        return per_node[:, :3], per_node[:, 3:]

    def rotary_inertia_share(self, modes_: np.ndarray) -> float:
        """max_j ψ_jᵀ dI ψ_j."""
        if modes_.shape[1] == 0:
            return 0.0
        rotary = invariants.rotary_modal_mass(self.system, self._full(modes_))
        return float(np.abs(np.diag(rotary)).max())


def _autospc_note(grids: GridGeometry, found: list[tuple[int, int]]) -> str:
    """One line: which components AUTOSPC held, by grid."""
    by_grid: dict[int, list[int]] = {}
    for node, comp in found:
        by_grid.setdefault(int(grids.ids[node]), []).append(comp + 1)
    items = [f"{g}:{''.join(str(c) for c in sorted(cs))}" for g, cs in sorted(by_grid.items())]
    shown = ", ".join(items[:12]) + (
        f" and {len(items) - 12} more grids" if len(items) > 12 else ""
    )
    return f"AUTOSPC held {len(found)} components without stiffness (GRID:components) {shown}"
