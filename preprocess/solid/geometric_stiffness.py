"""Geometric-stiffness stage: Eq. 22 for each unit load set, projected on the modes (Eq. 38).

``S⁽ᵏ⁾_ij = Φ_iᵀ K_G⁽ᵏ⁾ Φ_j = ∫ σ⁽ᵏ⁾_ab (∂φ_i,m/∂x_a)(∂φ_j,m/∂x_b) dV`` with the
existing stress ``σ⁽ᵏ⁾ = σ(d⁽ᵏ⁾)`` of unit load set k, evaluated exactly (no
stress recovery or projection).

Two equivalent paths:

- :func:`modal_geometric_stiffness` (used by the pipeline) never forms the
  N × N matrix K_G: it evaluates σ⁽ᵏ⁾ and the mode gradients at the quadrature
  points of every cell (compiled DOLFINx expressions) and contracts them — ν + 12
  cheap evaluations instead of 12 sparse-matrix assemblies and 12 ν mat-vecs.
- :func:`modal_geometric_stiffness_by_assembly` assembles K_G⁽ᵏ⁾ with the UFL form
  of Eq. 22 and projects it; the reference the fast path is tested against.

The quadrature rule is exact for the integrand on affine cells (see
:func:`_quadrature_degree`), so both paths agree to round-off there.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import fem, forms, solver

__all__ = [
    "modal_geometric_stiffness",
    "modal_geometric_stiffness_by_assembly",
    "quadrature_evaluator",
]


def modal_geometric_stiffness_by_assembly(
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


def _quadrature_degree(order: int, simplex: bool) -> int:
    """Degree making the rule exact for σ(d) ∇φ_i ∇φ_j on affine cells.

    Simplices: each factor has degree p − 1, so 3(p − 1) in total.
    Tensor-product cells: each factor has degree ≤ p per direction, so 3p per
    direction (basix's hexahedron rules count the degree per direction).
    """
    return max(3 * (order - 1), 1) if simplex else 3 * order


def quadrature_evaluator(disc: fem.SolidDiscretization) -> fem.QuadratureEvaluator:
    """The quadrature evaluator :func:`modal_geometric_stiffness` integrates Eq. 22 with."""
    order = disc.space.ufl_element().degree()
    simplex = disc.space.mesh.topology.cell_type.name in ("tetrahedron", "triangle")
    return fem.QuadratureEvaluator(disc, _quadrature_degree(order, simplex))


def modal_geometric_stiffness(
    disc: fem.SolidDiscretization,
    static_displacements: np.ndarray,
    modes: np.ndarray,
    progress: Callable[[int, int], None] | None = None,
    *,
    max_chunk_bytes: int = 32 * 2**20,
    evaluator: fem.QuadratureEvaluator | None = None,
) -> np.ndarray:
    """``S⁽ᵏ⁾ = Φᵀ K_G(σ(d⁽ᵏ⁾)) Φ`` by quadrature, without assembling K_G.

    Parameters and result as :func:`modal_geometric_stiffness_by_assembly`.
    Memory is bounded by processing cells in chunks of at most
    ``max_chunk_bytes`` of mode gradients (three arrays of that size live at once:
    the gradients, their weighted copy and the contraction with σ).  32 MB keeps the
    stage's peak well under the factorization's at 10⁵ DOFs (256 MB made the whole
    build's peak 1.38× the modal analysis's at 41k DOFs, docs/performance.md) and the
    products still large enough for BLAS.  ``evaluator``: one made before by
    :func:`quadrature_evaluator` for this discretization (saves compiling its expressions).
    """
    evaluator = evaluator or quadrature_evaluator(disc)
    n_dofs = static_displacements.shape[0]
    n_modes = modes.shape[1]
    n_sets = static_displacements.shape[1]
    n_cells, n_points = evaluator.n_cells, evaluator.n_points
    per_cell = n_modes * n_points * 9 * 8
    chunk = max(1, min(n_cells, max_chunk_bytes // max(per_cell, 1)))
    result = np.zeros((n_sets, n_modes, n_modes))
    for start in range(0, n_cells, chunk):
        cells = np.arange(start, min(start + chunk, n_cells), dtype=np.int32)
        weights = evaluator.volume_weights(cells)  # (c, q)
        grads = np.stack(
            [evaluator.displacement_gradient(modes[:, i], cells) for i in range(n_modes)]
        )  # (ν, c, q, 3, 3): grads[i, c, q, m, a] = ∂φ_i,m/∂x_a
        weighted = grads * weights[None, :, :, None, None]
        for k in range(n_sets):
            sigma = evaluator.stress(static_displacements[:n_dofs, k], cells)  # (c, q, 3, 3)
            # contracted[j, c, q, m, a] = Σ_b ∂φ_j,m/∂x_b σ_ba  (σ symmetric)
            contracted = np.matmul(grads, sigma[None])
            result[k] += weighted.reshape(n_modes, -1) @ contracted.reshape(n_modes, -1).T
            if progress and start + chunk >= n_cells:
                progress(k + 1, n_sets)
    return 0.5 * (result + result.transpose(0, 2, 1))
