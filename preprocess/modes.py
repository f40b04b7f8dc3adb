"""Modes stage: lowest modes of the clamped body, mass-normalized, clusters kept whole.

``K φ = ω² M φ`` by SLEPc shift-invert about 0; the converged vectors are
Rayleigh–Ritz-refined (exact M-orthonormality, ``Φᵀ M Φ = I``) and every cluster
of (near-)repeated frequencies is either kept whole or dropped whole
(DESIGN.md §7).  Within a cluster the basis is rotated so that each mode's
modal momentum ∫ φ dm points along one body axis, so reported directions are
meaningful for, e.g., the two bending modes of a square beam.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from dynamics.errors import InputError

from . import solver
from .spec import ModesSpec

__all__ = [
    "ModalBasis",
    "compute_modes",
    "cluster_slices",
    "orient_modes",
    "CLUSTER_TOLERANCE",
]

#: Relative frequency distance below which two modes form a cluster.
CLUSTER_TOLERANCE = 1e-3


@dataclass
class ModalBasis:
    """Mass-normalized modes.

    Attributes
    ----------
    omega : (ν,)
        Natural frequencies [rad/time], ascending.
    vectors : (N, ν)
        Mode shapes on all DOFs (blocked layout: node*3 + component).
    static_solver : preprocess.solver.StaticSolver
        Factorization of K, reused by the load stage.
    n_converged : int
    """

    omega: np.ndarray
    vectors: np.ndarray
    static_solver: solver.StaticSolver
    n_converged: int


def cluster_slices(omega: np.ndarray, tol: float = CLUSTER_TOLERANCE) -> list[slice]:
    """Contiguous groups of frequencies within ``tol`` (relative) of their neighbour."""
    groups, start = [], 0
    for i in range(1, omega.size + 1):
        if i == omega.size or omega[i] - omega[i - 1] > tol * max(omega[i], 1e-300):
            groups.append(slice(start, i))
            start = i
    return groups


def _rayleigh_ritz(stiffness, mass, vectors):
    kv = solver.matrix_times_columns(stiffness, vectors)
    mv = solver.matrix_times_columns(mass, vectors)
    k_small = vectors.T @ kv
    m_small = vectors.T @ mv
    k_small = 0.5 * (k_small + k_small.T)
    m_small = 0.5 * (m_small + m_small.T)
    lam, z = scipy.linalg.eigh(k_small, m_small)
    return lam, vectors @ z


def _align_cluster(vectors: np.ndarray, component_sums: np.ndarray) -> np.ndarray:
    """Rotate a cluster's modes so their momenta align with body axes.

    ``component_sums`` is the (p, 3) matrix of ∫ φ_j dm; the orthogonal polar
    factor of its restriction to the p dominant axes is the rotation.
    """
    p = vectors.shape[1]
    if p == 1 or p > 3:
        return vectors
    strength = np.linalg.norm(component_sums, axis=0)
    if strength.max() <= 1e-8 * max(np.abs(vectors).max(), 1e-300):
        return vectors
    axes = np.argsort(strength)[::-1][:p]
    b = component_sums[:, axes]  # (p, p): mode j, axis i
    u, _, vt = np.linalg.svd(b)
    rotation = u @ vt  # orthogonal; new modes = vectors @ rotation
    return vectors @ rotation


def orient_modes(omega: np.ndarray, vectors: np.ndarray, momentum_rows: np.ndarray) -> np.ndarray:
    """Align modes inside repeated-frequency clusters with body axes, then fix signs.

    Parameters
    ----------
    omega : (ν,)
    vectors : (N, ν)
        Mass-normalized modes (modified in place and returned).
    momentum_rows : (3, N)
        ``momentum_rows @ φ = ∫ φ dm``.

    Returns
    -------
    (N, ν) array
        Each cluster rotated so its modal momenta point along body axes; every
        mode's largest-magnitude DOF positive.
    """
    for g in cluster_slices(omega):
        if g.stop - g.start > 1:
            vectors[:, g] = _align_cluster(vectors[:, g], (momentum_rows @ vectors[:, g]).T)
    for j in range(vectors.shape[1]):
        i = int(np.argmax(np.abs(vectors[:, j])))
        if vectors[i, j] < 0:
            vectors[:, j] *= -1.0
    return vectors


def compute_modes(stiffness, mass, spec: ModesSpec, momentum_rows: np.ndarray) -> ModalBasis:
    """Solve for the modes the spec asks for.

    Parameters
    ----------
    stiffness, mass : PETSc.Mat
        Constrained K (unit diagonal at the clamp) and M (zero there).
    spec : ModesSpec
        A mode count, or all modes below ``max_frequency_hz``.
    momentum_rows : (3, N)
        ``X_aᵀ M`` for the unit translation fields (so ``momentum_rows @ φ = ∫ φ dm``),
        used only to align modes inside repeated-frequency clusters.
    """
    if spec.count is not None:
        n_request = spec.count + 4
    else:
        n_request = 12
    omega_max = None if spec.max_frequency_hz is None else 2 * np.pi * spec.max_frequency_hz
    while True:
        sol = solver.solve_generalized_eigenproblem(stiffness, mass, n_request)
        lam, vecs = _rayleigh_ritz(stiffness, mass, sol.vectors)
        omega_all = np.sqrt(np.clip(lam, 0.0, None))
        n_conv = omega_all.size
        if spec.count is not None:
            n_keep = min(spec.count, n_conv)
        else:
            n_keep = int(np.searchsorted(omega_all, omega_max, side="right"))
            if n_keep == 0:
                raise InputError(
                    f"no mode lies below max_frequency_hz = {spec.max_frequency_hz} Hz "
                    f"(the first is {omega_all[0] / (2 * np.pi):.4g} Hz); raise the limit"
                )
        # never cut inside a cluster: extend to the end of the cluster at n_keep
        groups = cluster_slices(omega_all)
        for g in groups:
            if g.start < n_keep < g.stop:
                n_keep = g.stop
        needs_more = n_keep >= n_conv and (spec.count is not None or omega_all[-1] <= omega_max)
        if not needs_more:
            break
        if n_request >= 500:
            raise InputError("more than 500 modes would be needed; lower max_frequency_hz")
        n_request = min(2 * n_request, 500)
    vecs = vecs[:, :n_keep]
    omega = omega_all[:n_keep]
    vecs = orient_modes(omega, vecs, momentum_rows)
    return ModalBasis(omega, vecs, sol.static_solver, n_conv)
