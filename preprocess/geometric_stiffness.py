"""Geometric-stiffness stage: Eq. 22 for each unit load set, projected on the modes (Eq. 38).

The existing stress of set k is ``σ(d⁽ᵏ⁾)`` evaluated inside the form (no stress
recovery or projection), ``K_G⁽ᵏ⁾`` is assembled with zero rows/columns at the
clamp, and ``S⁽ᵏ⁾ = Φᵀ K_G⁽ᵏ⁾ Φ``.  One compiled form and one matrix serve all sets.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import fem, forms, solver

__all__ = ["modal_geometric_stiffness"]


def modal_geometric_stiffness(
    disc: fem.SolidDiscretization,
    static_displacements: np.ndarray,
    modes: np.ndarray,
    progress: Callable[[int, int], None] | None = None,
) -> np.ndarray:
    """``S⁽ᵏ⁾ = Φᵀ K_G(σ(d⁽ᵏ⁾)) Φ`` for every static solution column.

    Parameters
    ----------
    disc : SolidDiscretization
    static_displacements : (N, m)
        d⁽ᵏ⁾ for m load sets.
    modes : (N, ν)
        Mass-normalized Φ.

    Returns
    -------
    (m, ν, ν) array, symmetrized (the form is symmetric; asymmetry is round-off).
    """
    existing = fem.displacement_function(disc, static_displacements[:, 0])
    sigma0 = forms.stress(existing, disc.lmbda, disc.mu)
    form = fem.compile_form(forms.geometric_stiffness_form(disc.trial, disc.test, sigma0, disc.dx))
    matrix = None
    n_sets = static_displacements.shape[1]
    result = np.empty((n_sets, modes.shape[1], modes.shape[1]))
    for k in range(n_sets):
        existing.x.array[: static_displacements.shape[0]] = static_displacements[:, k]
        existing.x.scatter_forward()
        if matrix is None:
            matrix = fem.assemble(form, [disc.clamp_bc], diagonal=0.0)
        else:
            fem.assemble_into(matrix, form, [disc.clamp_bc], diagonal=0.0)
        projected = modes.T @ solver.matrix_times_columns(matrix, modes)
        result[k] = 0.5 * (projected + projected.T)
        if progress:
            progress(k + 1, n_sets)
    return result
