"""Loads stage: the 12 unit inertia-force sets of Eq. 28 and their static solutions.

Unit kinematics (DESIGN.md §2): ``X⁽ᵏ⁾ = b_a`` for k = 1..3 and ``X⁽ᵏ⁾ = x_j b_a``
for k = 4 + 3(j−1) + (a−1).  With the consistent mass the nodal load is
``f⁽ᵏ⁾ = −M X⁽ᵏ⁾`` (exact: the fields are linear, hence in the FE space), so that
``Σ_k A_k f⁽ᵏ⁾ = −M (a0 + D r)`` is the inertia load of the frame's motion.
Each set is solved on the one factorization of K from the modes stage.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dynamics.model import N_LOAD_SETS

from . import solver

__all__ = ["N_FORCE_SETS", "unit_kinematic_fields", "unit_load_vectors", "solve_unit_loads"]

N_FORCE_SETS = 12


def unit_kinematic_fields(node_coordinates: np.ndarray) -> np.ndarray:
    """Nodal fields X⁽ᵏ⁾ of the 12 unit inertia-force sets.

    Parameters
    ----------
    node_coordinates : (n, 3)

    Returns
    -------
    (12, n, 3) array
        ``X[k-1, node, a]``.
    """
    n = node_coordinates.shape[0]
    fields = np.zeros((N_FORCE_SETS, n, 3))
    for a in range(3):
        fields[a, :, a] = 1.0
    for j in range(3):
        for a in range(3):
            fields[3 + 3 * j + a, :, a] = node_coordinates[:, j]
    return fields


def unit_load_vectors(
    mass_unconstrained, fields: np.ndarray, clamped_nodes: np.ndarray
) -> np.ndarray:
    """``f⁽ᵏ⁾ = −M X⁽ᵏ⁾`` for each field, with zero rows at the clamp.

    The product uses the *unconstrained* consistent mass: clamped nodes move
    with B too, and their mass couples into the free rows.  Rows of clamped
    DOFs are then zeroed (that part of the load goes straight into the clamp).

    Parameters
    ----------
    mass_unconstrained : PETSc.Mat
        Vector consistent mass without boundary conditions.
    fields : (m, n, 3)
    clamped_nodes : (n_c,) int

    Returns
    -------
    (N, m) array
    """
    flat = fields.reshape(fields.shape[0], -1).T
    out = -solver.matrix_times_columns(mass_unconstrained, flat)
    dofs = (3 * np.asarray(clamped_nodes)[:, None] + np.arange(3)).ravel()
    out[dofs, :] = 0.0
    return out


def solve_unit_loads(
    static_solver: solver.StaticSolver,
    loads: np.ndarray,
    progress: Callable[[int, int], None] | None = None,
) -> np.ndarray:
    """Static displacements ``K d⁽ᵏ⁾ = f⁽ᵏ⁾`` for every column of ``loads`` (N, m)."""
    out = np.empty_like(loads)
    for k in range(loads.shape[1]):
        out[:, k] = static_solver.solve(loads[:, k], what=f"unit load set {k + 1}")
        if progress:
            progress(k + 1, loads.shape[1])
    return out


assert N_FORCE_SETS <= N_LOAD_SETS
