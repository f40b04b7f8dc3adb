"""Equations of motion of one flexible body, ``M(q) u̇ = f(q, u, t)``.

Generalized speeds (paper Eqs. 10–12): ``u = (v, ω, q̇)`` with ``v = u1..3``
the B components of the velocity of O, ``ω = u4..6`` the angular velocity of
B in N and ``q̇ = u7..6+ν``.  Everything is in B components.

The equations are Kane's (equivalently the Boltzmann–Hamel / Kirchhoff
equations) for the kinetic energy of the modal displacement field
``u = Φ q`` (exact in it: paper Eqs. 13–19 with the Ho–Herber invariants)
*plus* the second-order displacement ``u₂`` whose moments are fixed by the
motion-stiffness matrices, ``∫ X⁽ᵏ⁾ · u₂ dm = ½ qᵀ S⁽ᵏ⁾ q`` (Eq. 38, the
work of the unit inertia loads through the foreshortening).  With that term
the modal equations get exactly the paper's motion-stiffness term
``Σ_k A_k S⁽ᵏ⁾ q`` of Eq. 40 (``A_k`` from the actual accelerations), and the
six rigid-body equations get its reciprocal O(q²) terms, so that the mass
matrix is symmetric and energy and momentum are exact invariants.  See
``docs/theory.md`` for the derivation and how this relates to the paper's
first-order, unsymmetric form (Eq. 41): the modal equations are identical;
the rigid rows differ by O(q²), the order the paper neglects.

With the motion of B prescribed the modal equations are linear with
time-varying coefficients::

    q̈ + G(t) q̇ + K(t) q = r(t)
    G_ij = 2 ω·g_ji + 2 ζ_i ω_i δ_ij
    K_ij = ω_i² δ_ij + D:E_ij + Σ_k A_k S⁽ᵏ⁾_ij          (last term: motion stiffness)
    r_i  = Q_i − C_i·a0 − Γ_i·α − (ωωᵀ − |ω|²U):D_i + ωᵀ W_i ω

(``Γ_i·α + (ωωᵀ−|ω|²U):D_i = D:D_i`` when the body has no rotary inertia;
``W_i`` is the first-order rotary-inertia term built from the couple columns
of ``modal_forcing``.)

One implementation per quantity: the functions evaluate n states (or instants)
at once — ``(n, …)`` arrays — and the one-state functions
(:func:`mass_matrix`, :func:`mass_and_right_hand_side`,
:func:`prescribed_modal_system`, :func:`frame_outputs`, …) are those with
n = 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexbody.core.model import FlexibleBodyModel

from .kinematics import FrameHistory, couple_coefficients, couple_quadratic_matrix, cross
from .motion import FrameState

__all__ = [
    "BodyTerms",
    "body_terms",
    "mass_matrix",
    "velocity_terms",
    "right_hand_side",
    "mass_and_right_hand_side",
    "speed_derivatives",
    "kinetic_energy",
    "strain_energy",
    "momenta",
    "prescribed_modal_system",
    "prescribed_modal_accelerations",
    "prescribed_modal_system_batch",
    "prescribed_modal_system_terms",
    "ModalSystemTerms",
    "modal_system_matrices",
    "hub_loads",
    "frame_outputs",
    "frame_outputs_batch",
    "mass_and_right_hand_side_batch",
]

_I3 = np.eye(3)
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


@dataclass(frozen=True)
class BodyTerms:
    """Arrays the equations need, precomputed once from a model (read-only).

    Built by :func:`body_terms`; shapes use ν modes.

    Attributes
    ----------
    n_modes : int
    mass : float
        ``m`` [mass].
    first_moment : (3,)
        ``c`` [mass·length].
    inertia : (3, 3)
        ``J`` about O [mass·length²].
    modal_momentum : (ν, 3)
        ``C_j``.
    modal_angular_momentum : (ν, 3)
        ``Γ_j`` (rotary inertia included).
    inertia_first_order : (ν, 3, 3)
        ``∂J/∂q_j`` at q = 0: ``2 tr(D_j) U − D_j − D_jᵀ + 2 W_j``.
    inertia_second_order : (ν, ν, 3, 3)
        ``tr(E_jk) U − E_jk`` (``J`` gets ``Σ q_j q_k`` of it).
    modal_first_moment : (ν, 3, 3)
        ``D_j``.
    modal_second_moment : (ν, ν, 3, 3)
        ``E_jk``.
    modal_cross_moment : (ν, ν, 3)
        ``g_jk``.
    rotary_quadratic : (ν, 3, 3)
        ``W_j`` with ``ωᵀ W_j ω = Σ_{k≥16} A_k(ω) (Φᵀ t⁽ᵏ⁾)_j``.
    stiffness : (ν,)
        ``ω_i²`` [1/time²].
    damping : (ν,)
        ``2 ζ_i ω_i`` [1/time].
    motion_stiffness : (21, ν, ν) or None
        Symmetrized ``S⁽ᵏ⁾``; None for the conventional theory.
    stiffness_basis : (9 or 30, ν·ν)
        Rows ``E_ij[a, b]`` (multiplying ``D_ab``, row-major) then, with motion
        stiffness, ``S⁽ᵏ⁾_ij`` (multiplying ``A_k``): the time-varying part of
        ``K(t)`` of the prescribed-motion modal system.
    """

    n_modes: int
    mass: float
    first_moment: np.ndarray
    inertia: np.ndarray
    modal_momentum: np.ndarray
    modal_angular_momentum: np.ndarray
    inertia_first_order: np.ndarray
    inertia_second_order: np.ndarray
    modal_first_moment: np.ndarray
    modal_second_moment: np.ndarray
    modal_cross_moment: np.ndarray
    rotary_quadratic: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    motion_stiffness: np.ndarray | None
    stiffness_basis: np.ndarray

    @property
    def n_speeds(self) -> int:
        """``6 + ν``."""
        return 6 + self.n_modes


def body_terms(
    model: FlexibleBodyModel, *, motion_stiffness: bool = True, damping_ratio=0.0
) -> BodyTerms:
    """Precompute the equation coefficients of ``model``.

    Parameters
    ----------
    model : FlexibleBodyModel
    motion_stiffness : bool
        Include the motion stiffness (present theory); False gives the
        conventional theory of the paper's dashed curves.
    damping_ratio : float or (ν,) array
        Modal damping ratios ζ_i (≥ 0).

    Returns
    -------
    BodyTerms
    """
    nu = model.n_modes
    zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=float), (nu,)).copy()
    d = model.modal_first_moment
    e = model.modal_second_moment
    eye = np.eye(3)
    tr_d = np.trace(d, axis1=1, axis2=2)
    w_rot = couple_quadratic_matrix(model.modal_forcing[:, 15:21])
    j1 = 2.0 * tr_d[:, None, None] * eye - d - np.swapaxes(d, 1, 2) + 2.0 * w_rot
    tr_e = np.trace(e, axis1=2, axis2=3)
    j2 = tr_e[:, :, None, None] * eye - e
    s = None
    basis = np.transpose(e, (2, 3, 0, 1)).reshape(9, nu * nu)
    if motion_stiffness and np.any(model.motion_stiffness != 0.0):
        s = 0.5 * (model.motion_stiffness + np.swapaxes(model.motion_stiffness, 1, 2))
        basis = np.concatenate([basis, s.reshape(21, nu * nu)])
    return BodyTerms(
        n_modes=nu,
        mass=model.mass,
        first_moment=model.first_moment,
        inertia=model.inertia,
        modal_momentum=model.modal_momentum,
        modal_angular_momentum=model.modal_angular_momentum,
        inertia_first_order=j1,
        inertia_second_order=j2,
        modal_first_moment=d,
        modal_second_moment=e,
        modal_cross_moment=model.modal_cross_moment,
        rotary_quadratic=w_rot,
        stiffness=model.omega**2,
        damping=2.0 * zeta * model.omega,
        motion_stiffness=s,
        stiffness_basis=basis,
    )


# ---------------------------------------------------------------- helpers
def _rows(x, size: int) -> np.ndarray:
    """``x`` as a float array of rows of ``size`` entries: (size,) → (1, size)."""
    return np.asarray(x, dtype=float).reshape(-1, size)


def _history_of(state: FrameState) -> FrameHistory:
    """The one-instant :class:`FrameHistory` of ``state``."""
    return FrameHistory(
        *(
            _rows(a, 3)
            for a in (
                state.velocity,
                state.velocity_rate,
                state.angular_velocity,
                state.angular_acceleration,
            )
        )
    )


def _generalized_forces(terms: BodyTerms, force, torque, modal_force) -> np.ndarray | None:
    """``(F, τ_O, Q)`` (6+ν,) from its parts (None where none is given)."""
    if force is None and torque is None and modal_force is None:
        return None
    gen = np.zeros(terms.n_speeds)
    if force is not None:
        gen[0:3] += force
    if torque is not None:
        gen[3:6] += torque
    if modal_force is not None:
        gen[6:] += modal_force
    return gen


def _p_matrix(x: np.ndarray) -> np.ndarray:
    """``P[..., a, j]`` from 21-vectors ``x[..., k]`` (entries k = 4+3j+a)."""
    return np.swapaxes(x[..., 3:12].reshape(x.shape[:-1] + (3, 3)), -1, -2)


def _inertia_map(x: np.ndarray) -> np.ndarray:
    """Inertia change due to ``u₂`` with ``∫ X⁽ᵏ⁾·u₂ dm = x_k``, (..., 3, 3).

    ``2 tr(P) U − P − Pᵀ − 2 W(x_16..21)`` (translational part from
    ``P = ∫ u₂ rᵀ dm``; rotational part from the couple sets).
    """
    p = _p_matrix(x)
    tr = np.trace(p, axis1=-2, axis2=-1)[..., None, None]
    return (
        2.0 * tr * _I3 - p - np.swapaxes(p, -1, -2) - 2.0 * couple_quadratic_matrix(x[..., 15:21])
    )


def _angular_map(x: np.ndarray) -> np.ndarray:
    """Angular-momentum change ``∫ r × u₂ dm + Λ`` for moments ``x``, (..., 3)."""
    p = _p_matrix(x)
    return np.einsum("abc,...cb->...a", _EPS, p) + x[..., 12:15]


def _stacked(array: np.ndarray, axis: int) -> np.ndarray:
    """``array`` with ``axis`` moved first and the rest flattened: x @ it contracts ``axis``."""
    order = (axis, *(i for i in range(array.ndim) if i != axis))
    return np.ascontiguousarray(array.transpose(order)).reshape(array.shape[axis], -1)


# ------------------------------------------------------------ n states at once
@dataclass(frozen=True)
class _Config:
    s: np.ndarray  # (n, 3) first moment of the deformed body
    b: np.ndarray  # (n, 3, ν) ∂s/∂q
    j: np.ndarray  # (n, 3, 3) inertia about O
    dj: np.ndarray  # (n, ν, 3, 3) ∂J/∂q_i
    h: np.ndarray  # (n, 3, ν) ∂(∫ρ×ρ̇ dm)/∂q̇


def _configuration(terms: BodyTerms, q: np.ndarray) -> _Config:
    """The deformed body's ``s``, ``B``, ``J``, ``∂J/∂q``, ``H`` at configurations ``q`` (n, ν)."""
    nu = terms.n_modes
    n = q.shape[0]
    s = terms.first_moment + q @ terms.modal_momentum
    b = np.broadcast_to(terms.modal_momentum.T, (n, 3, nu))
    j1 = terms.inertia_first_order.reshape(nu, 9)
    j2 = terms.inertia_second_order.reshape(nu, nu * 9)
    j2q = (q @ j2).reshape(n, nu, 9)  # Σ_j q_j X_jk
    j = terms.inertia + (q @ j1 + np.einsum("nk,nkx->nx", q, j2q)).reshape(n, 3, 3)
    j2_other = (q @ _stacked(terms.inertia_second_order, 1)).reshape(n, nu, 9)  # Σ_k X_ik q_k
    dj = (j1 + j2q + j2_other).reshape(n, nu, 3, 3)
    h = terms.modal_angular_momentum.T + np.swapaxes(
        (q @ terms.modal_cross_moment.reshape(nu, nu * 3)).reshape(n, nu, 3), 1, 2
    )
    if terms.motion_stiffness is not None:
        sq = (q @ _stacked(terms.motion_stiffness, 2)).reshape(n, 21, nu)  # S_k q
        quad = 0.5 * np.einsum("nki,ni->nk", sq, q)  # ½ qᵀ S_k q
        s = s + quad[:, 0:3]
        b = b + sq[:, 0:3, :]
        sq_t = np.swapaxes(sq, 1, 2)  # (n, ν, 21)
        j = j + _inertia_map(quad)
        dj = dj + _inertia_map(sq_t)
        h = h + np.swapaxes(_angular_map(sq_t), 1, 2)
    return _Config(s=s, b=b, j=j, dj=dj, h=h)


def _mass(terms: BodyTerms, cfg: _Config) -> np.ndarray:
    """``M(q)`` of each configuration, (n, 6+ν, 6+ν) (block form: :func:`mass_matrix`)."""
    nu = terms.n_modes
    n = cfg.s.shape[0]
    m = np.zeros((n, 6 + nu, 6 + nu))
    m[:, 0:3, 0:3] = terms.mass * _I3
    sx = np.zeros((n, 3, 3))
    sx[:, 0, 1], sx[:, 0, 2], sx[:, 1, 2] = -cfg.s[:, 2], cfg.s[:, 1], -cfg.s[:, 0]
    sx[:, 1, 0], sx[:, 2, 0], sx[:, 2, 1] = cfg.s[:, 2], -cfg.s[:, 1], cfg.s[:, 0]
    m[:, 0:3, 3:6] = -sx
    m[:, 3:6, 0:3] = sx
    m[:, 0:3, 6:] = cfg.b
    m[:, 6:, 0:3] = np.swapaxes(cfg.b, 1, 2)
    m[:, 3:6, 3:6] = cfg.j
    m[:, 3:6, 6:] = cfg.h
    m[:, 6:, 3:6] = np.swapaxes(cfg.h, 1, 2)
    m[:, 6:, 6:] = np.eye(nu)
    return m


def _velocity_terms(
    terms: BodyTerms, q: np.ndarray, u: np.ndarray, cfg: _Config, modal_rows: bool = True
):
    """``n(q, u)`` of n states, (n, 6+ν) (rigid rows only: (n, 6)), with ``Jω``, ``Bq̇``, ``Hq̇``."""
    nu = terms.n_modes
    v, w, qd = u[:, 0:3], u[:, 3:6], u[:, 6:]
    bqd = np.einsum("nai,ni->na", cfg.b, qd)
    hqd = np.einsum("nai,ni->na", cfg.h, qd)
    wxv = cross(w, v)
    n_v = terms.mass * wxv + cross(w, cross(w, cfg.s)) + 2.0 * cross(w, bqd)
    jdot = np.einsum("ni,niab->nab", qd, cfg.dj)  # Σ_i q̇_i ∂J/∂q_i
    jw = np.einsum("nab,nb->na", cfg.j, w)
    n_w = cross(cfg.s, wxv) + cross(w, jw) + np.einsum("nab,nb->na", jdot, w) + cross(w, hqd)
    if terms.motion_stiffness is not None:
        sqd = (qd @ _stacked(terms.motion_stiffness, 2)).reshape(qd.shape[0], 21, nu)
        qsq = np.einsum("nki,ni->nk", sqd, qd)  # q̇ᵀ S_k q̇
        n_v = n_v + qsq[:, 0:3]
        n_w = n_w + _angular_map(qsq)
    if not modal_rows:
        return np.concatenate([n_v, n_w], axis=1), jw, bqd, hqd
    # 2 Σ_j (ω·g_ji) q̇_j + B_i·(ω × v) − ½ ωᵀ ∂J/∂q_i ω
    g_t = np.swapaxes(terms.modal_cross_moment, 0, 1).reshape(nu * nu, 3)
    gyro = 2.0 * (w @ g_t.T).reshape(-1, nu, nu)
    n_q = np.einsum("nij,nj->ni", gyro, qd) + np.einsum("nai,na->ni", cfg.b, wxv)
    # ½ ωᵀ ∂J/∂q_i ω contracted over a, then b: the order einsum's optimizer chose, without
    # its ~25 µs of path search per call
    n_q = n_q - 0.5 * np.einsum("nib,nb->ni", np.einsum("niab,na->nib", cfg.dj, w), w)
    n_q = n_q + terms.stiffness * q + terms.damping * qd
    return np.concatenate([n_v, n_w, n_q], axis=1), jw, bqd, hqd


def mass_and_right_hand_side_batch(
    terms: BodyTerms, q, speeds, *, generalized_forces=None
) -> tuple[np.ndarray, np.ndarray]:
    """``(M(q), f(q, u))`` of ``M(q) u̇ = f`` for n states (one configuration evaluation).

    Parameters
    ----------
    terms : BodyTerms
    q : (n, ν)
    speeds : (n, 6+ν)
    generalized_forces : (6+ν,) or (n, 6+ν) or None
        ``(F, τ_O, Q)``: external force, torque about O and modal forces.

    Returns
    -------
    M : (n, 6+ν, 6+ν)
    f : (n, 6+ν)
    """
    q = np.asarray(q, dtype=float)
    u = np.asarray(speeds, dtype=float)
    cfg = _configuration(terms, q)
    f = -_velocity_terms(terms, q, u, cfg)[0]
    if generalized_forces is not None:
        f = f + generalized_forces
    return _mass(terms, cfg), f


# ------------------------------------------------- prescribed motion, n instants
@dataclass(frozen=True)
class ModalSystemTerms:
    """The prescribed-motion modal system at n instants as combinations of constant matrices.

    ``G_n = g_const + Σ_p g_coef[n, p] g_basis[p]``,
    ``K_n = k_const + Σ_p k_coef[n, p] k_basis[p]`` and ``r_n`` (M = U), from
    :func:`prescribed_modal_system_terms`.

    Attributes
    ----------
    g_const : (ν, ν)  [1/time]
        Modal damping ``2 ζ_i ω_i δ_ij``.
    g_coef : (n, pg)  [rad/time], g_basis : (pg, ν, ν)
        ``2 ω_a`` and ``g_ja`` (the axes a where ω is not zero at every instant).
    k_const : (ν, ν)  [1/time²]
        ``ω_i² δ_ij``.
    k_coef : (n, pk)  [1/time²], k_basis : (pk, ν, ν)
        The ``D_ab`` (and, with motion stiffness, ``A_k``) that are not zero at
        every instant, and their ``E_ij[a, b]`` (``S⁽ᵏ⁾_ij``) matrices.
    r : (n, ν)
    """

    g_const: np.ndarray
    g_coef: np.ndarray
    g_basis: np.ndarray
    k_const: np.ndarray
    k_coef: np.ndarray
    k_basis: np.ndarray
    r: np.ndarray


def prescribed_modal_system_terms(
    terms: BodyTerms, history: FrameHistory, modal_force=None, *, prune: bool = True
) -> ModalSystemTerms:
    """:func:`prescribed_modal_system` at n instants, as coefficients of constant matrices.

    ``K(t) = Λ + Σ_ab D_ab(t) E_··[a, b] (+ Σ_k A_k(t) S⁽ᵏ⁾)`` and
    ``G(t) = 2 Σ_a ω_a(t) g_·a + diag(2 ζ ω)``: every time dependence is a
    scalar function times a constant ν × ν matrix.  Coefficients that vanish at
    every instant (a spin about one axis excites 1 of the 3 ω and about 12 of
    the 30 A_k) are left out.

    Parameters
    ----------
    terms : BodyTerms
    history : FrameHistory
        Motion of B at the n instants.
    modal_force : (n, ν) array or None
        External modal forces at the instants.
    prune : bool
        Leave out the coefficients that vanish at every instant (default); False keeps
        all 3 ω and all 9 (30) A_k columns in a fixed order, so that several motions of
        one body share one basis (:mod:`flexbody.dynamics.sweep`).

    Returns
    -------
    ModalSystemTerms
    """
    nu = terms.n_modes
    w = np.asarray(history.angular_velocity, dtype=float)
    alpha = np.asarray(history.angular_acceleration, dtype=float)
    a0 = history.origin_acceleration
    n = w.shape[0]
    ww = np.einsum("ni,nj->nij", w, w)
    centripetal = ww - np.einsum("ni,ni->n", w, w)[:, None, None] * _I3
    d_mat = centripetal.copy()
    d_mat[:, 0, 1] -= alpha[:, 2]
    d_mat[:, 0, 2] += alpha[:, 1]
    d_mat[:, 1, 0] += alpha[:, 2]
    d_mat[:, 1, 2] -= alpha[:, 0]
    d_mat[:, 2, 0] -= alpha[:, 1]
    d_mat[:, 2, 1] += alpha[:, 0]
    # G_ij = 2 ω·g_ji + damping δ_ij
    g_t = np.swapaxes(terms.modal_cross_moment, 0, 1).reshape(nu * nu, 3)
    w_on = np.any(w != 0.0, axis=0) | (not prune)
    coeff = d_mat.reshape(n, 9)
    if terms.motion_stiffness is not None:
        coeff = np.concatenate(
            [
                coeff,
                a0,
                np.swapaxes(d_mat, 1, 2).reshape(n, 9),
                couple_coefficients(w, alpha),
            ],
            axis=1,
        )
    on = np.any(coeff != 0.0, axis=0) | (not prune)
    r = -a0 @ terms.modal_momentum.T - alpha @ terms.modal_angular_momentum.T
    r = r - centripetal.reshape(n, 9) @ terms.modal_first_moment.reshape(nu, 9).T
    r = r + ww.reshape(n, 9) @ terms.rotary_quadratic.reshape(nu, 9).T
    if modal_force is not None:
        r = r + np.asarray(modal_force, dtype=float).reshape(n, nu)
    return ModalSystemTerms(
        g_const=np.diag(terms.damping),
        g_coef=2.0 * w[:, w_on],
        g_basis=np.ascontiguousarray(g_t[:, w_on].T).reshape(-1, nu, nu),
        k_const=np.diag(terms.stiffness),
        k_coef=np.ascontiguousarray(coeff[:, on]),
        k_basis=terms.stiffness_basis[on].reshape(-1, nu, nu),
        r=r,
    )


def prescribed_modal_system_batch(
    terms: BodyTerms, history: FrameHistory, modal_force=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`prescribed_modal_system` at n instants at once.

    The same coefficients, assembled as a few matrix products over all
    instants from :func:`prescribed_modal_system_terms`: ``K = A(t) · basis``
    (one (n, 9 or 30) × (9 or 30, ν²) product), ``G = 2 ω(t) · g`` and ``r``
    from the invariants.

    Parameters
    ----------
    terms : BodyTerms
    history : FrameHistory
        Motion of B at the n instants.
    modal_force : (n, ν) array or None
        External modal forces at the instants.

    Returns
    -------
    G : (n, ν, ν)  [1/time]
    K : (n, ν, ν)  [1/time²]
    r : (n, ν)
    """
    return modal_system_matrices(prescribed_modal_system_terms(terms, history, modal_force))


def modal_system_matrices(
    system: ModalSystemTerms,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(G, K, r)`` of shapes (n, ν, ν), (n, ν, ν), (n, ν) from :class:`ModalSystemTerms`.

    The whole constant parts are added (as the step kernel does), not only their
    diagonals: :func:`prescribed_modal_system_terms` makes them diagonal, other
    callers need not.
    """
    n, nu = system.r.shape
    g = (system.g_coef @ system.g_basis.reshape(-1, nu * nu)).reshape(n, nu, nu)
    g += system.g_const
    k = (system.k_coef @ system.k_basis.reshape(-1, nu * nu)).reshape(n, nu, nu)
    k += system.k_const
    return g, k, system.r


#: Instants per block of :func:`frame_outputs_batch` (its (n, 21 ν) temporaries stay in
#: cache; a 20 000-sample run of 8 modes: 0.034-0.038 s against 0.040-0.100 s in one block).
_OUTPUT_BLOCK = 4096


def frame_outputs_batch(
    terms: BodyTerms, history: FrameHistory, q, qdot, qddot, *, force=None, torque=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Hub loads, kinetic energy and momenta for prescribed motion of B at n instants.

    Rows 1–6 of ``M(q) u̇ + n(q, u)`` and ``M(q) u`` written out block by block
    (:func:`mass_matrix`, :func:`velocity_terms`) for all instants, without
    forming the (6+ν)² mass matrix of each.

    Parameters
    ----------
    terms : BodyTerms
    history : FrameHistory
        Motion of B at the n instants.
    q, qdot, qddot : (n, ν) arrays
    force, torque : (3,) or (n, 3) or None
        External force on the body [force] and torque about O [force·length] also
        acting (the support supplies the rest).

    Returns
    -------
    hub_force : (n, 3)  [force], on the body at O
    hub_torque : (n, 3)  [force·length], about O
    kinetic : (n,)  [force·length]
    linear_momentum : (n, 3)
    angular_momentum : (n, 3)  about O
    """
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qdot, dtype=float)
    qdd = np.asarray(qddot, dtype=float)
    n = q.shape[0]
    if n > _OUTPUT_BLOCK:  # rows are independent: blocks keep the temporaries in cache
        outs = [np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty((n, 3)), np.empty((n, 3))]
        per_row = [np.ndim(x) == 2 and np.shape(x)[0] == n for x in (force, torque)]
        for start in range(0, n, _OUTPUT_BLOCK):
            rows = slice(start, min(start + _OUTPUT_BLOCK, n))
            part = FrameHistory(
                *(
                    np.asarray(a, dtype=float)[rows]
                    for a in (
                        history.velocity,
                        history.velocity_rate,
                        history.angular_velocity,
                        history.angular_acceleration,
                    )
                )
            )
            block = frame_outputs_batch(
                terms,
                part,
                q[rows],
                qd[rows],
                qdd[rows],
                force=force[rows] if per_row[0] else force,
                torque=torque[rows] if per_row[1] else torque,
            )
            for out, value in zip(outs, block, strict=True):
                out[rows] = value
        return tuple(outs)
    nu = terms.n_modes
    v = np.asarray(history.velocity, dtype=float)
    w = np.asarray(history.angular_velocity, dtype=float)
    v_rate = np.asarray(history.velocity_rate, dtype=float)
    alpha = np.asarray(history.angular_acceleration, dtype=float)
    # Rows 1-6 need B, H and Σ_i q̇_i ∂J/∂q_i only as products with q̇ and q̈, so the
    # per-mode (n, ν, 3, 3) and (n, 3, ν) tensors of _configuration are never formed:
    # with X_jk = tr(E_jk) U − E_jk and X̃_jk = X_jk + X_kj,
    #   J = J₀ + Σ_j q_j J1_j + ½ Σ_jk q_j q_k X̃_jk,
    #   Σ_i q̇_i ∂J/∂q_i = Σ_i q̇_i (J1_i + Σ_j q_j X̃_ji),
    #   B x = Cᵀ x,  H x = Γᵀ x + Σ_ij q_j x_i g_ji  (x = q̇, q̈),
    # plus, with motion stiffness, the linear maps of y_k = (S_k q)·x (B, H, ∂J/∂q terms).
    s = terms.first_moment + q @ terms.modal_momentum
    j1 = terms.inertia_first_order.reshape(nu, 9)
    x2 = terms.inertia_second_order + np.swapaxes(terms.inertia_second_order, 0, 1)
    # Every term quadratic in the modal coordinates is a bilinear form Σ_jk a_j b_k T_jk,
    # i.e. the outer product (a ⊗ b) (n, ν²) times T flattened (ν², ·): one matrix
    # product per pair (a, b) for all of them, no (n, ν, ·) temporaries:
    #   Σ_jk q_j q_k X̃_jk (J),  Σ_jk q_j q̇_k X̃_jk (J̇),  Σ_jk q_j x_k g_jk (H x),
    #   (S_k q)·x = Σ_ij x_i S_k,ij q_j and q̇ᵀ S_k q̇ (motion stiffness).
    x2_flat = x2.reshape(nu * nu, 9)
    g_flat = terms.modal_cross_moment.reshape(nu * nu, 3)
    with_s = terms.motion_stiffness is not None
    # s_flat[(j, i), k] = S_k,ij, so that (q ⊗ x) @ s_flat = (S_k q)·x
    s_flat = (
        np.ascontiguousarray(terms.motion_stiffness.transpose(2, 1, 0)).reshape(nu * nu, 21)
        if with_s
        else np.zeros((nu * nu, 0))
    )

    def outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a[:, :, None] * b[:, None, :]).reshape(n, nu * nu)

    qq = outer(q, q) @ np.concatenate([x2_flat, s_flat], axis=1)
    qqd = outer(q, qd) @ np.concatenate([x2_flat, g_flat, s_flat], axis=1)
    qqdd = outer(q, qdd) @ np.concatenate([g_flat, s_flat], axis=1)
    j = terms.inertia + (q @ j1 + 0.5 * qq[:, :9]).reshape(n, 3, 3)
    jdot = (qd @ j1 + qqd[:, :9]).reshape(n, 3, 3)
    bqd = qd @ terms.modal_momentum
    bqdd = qdd @ terms.modal_momentum
    hqd = qd @ terms.modal_angular_momentum + qqd[:, 9:12]
    hqdd = qdd @ terms.modal_angular_momentum + qqdd[:, 0:3]
    wxv = cross(w, v)
    jw = np.einsum("nab,nb->na", j, w)
    if with_s:
        quad = 0.5 * qq[:, 9:]  # ½ qᵀ S_k q
        y_qd = qqd[:, 12:]  # (S_k q)·q̇
        y_qdd = qqdd[:, 3:]  # (S_k q)·q̈
        qsq = outer(qd, qd) @ s_flat  # q̇ᵀ S_k q̇
        s = s + quad[:, 0:3]
        j = j + _inertia_map(quad)
        jdot = jdot + _inertia_map(y_qd)
        jw = np.einsum("nab,nb->na", j, w)
        bqd = bqd + y_qd[:, 0:3]
        bqdd = bqdd + y_qdd[:, 0:3]
        hqd = hqd + _angular_map(y_qd)
        hqdd = hqdd + _angular_map(y_qdd)
    n_v = terms.mass * wxv + cross(w, cross(w, s)) + 2.0 * cross(w, bqd)
    n_w = cross(s, wxv) + cross(w, jw) + np.einsum("nab,nb->na", jdot, w)
    n_w += cross(w, hqd)
    if terms.motion_stiffness is not None:
        n_v = n_v + qsq[:, 0:3]
        n_w = n_w + _angular_map(qsq)
    # M[0:3] u̇ = m v̇ − s × α + B q̈ ;  M[3:6] u̇ = s × v̇ + J α + H q̈
    hub_f = terms.mass * v_rate - cross(s, alpha) + bqdd + n_v
    hub_t = cross(s, v_rate) + np.einsum("nab,nb->na", j, alpha) + hqdd + n_w
    if force is not None:
        hub_f = hub_f - np.asarray(force, dtype=float)
    if torque is not None:
        hub_t = hub_t - np.asarray(torque, dtype=float)
    lin = terms.mass * v - cross(s, w) + bqd
    ang = cross(s, v) + jw + hqd
    # q̇·(Bᵀ v + Hᵀ ω + q̇) = v·(B q̇) + ω·(H q̇) + q̇·q̇
    kinetic = 0.5 * (
        np.einsum("na,na->n", v, lin + bqd)
        + np.einsum("na,na->n", w, ang + hqd)
        + np.einsum("ni,ni->n", qd, qd)
    )
    return hub_f, hub_t, kinetic, lin, ang


# ------------------------------------------------------ one state (n = 1 views)
def mass_matrix(terms: BodyTerms, q) -> np.ndarray:
    """Symmetric mass matrix ``M(q)`` of Eq. 19, (6+ν, 6+ν).

    Block form ``[[m U, −[s×], B], [[s×], J(q), H(q)], [Bᵀ, Hᵀ, I]]`` with
    ``s(q)`` the first moment of the deformed body, ``B = ∂s/∂q``,
    ``J(q)`` its inertia about O and ``H = ∂(∫ρ×ρ̇ dm)/∂q̇``.

    Parameters
    ----------
    terms : BodyTerms
    q : (ν,)
        Modal coordinates.
    """
    q = _rows(q, terms.n_modes)
    return _mass(terms, _configuration(terms, q))[0]


def velocity_terms(terms: BodyTerms, q, speeds) -> np.ndarray:
    """Velocity-dependent and stiffness terms ``n(q, u)``, (6+ν,).

    Kane's equations read ``M(q) u̇ + n(q, u) = (F, τ_O, Q)`` with ``F`` the
    resultant force, ``τ_O`` the resultant torque about O (B components) and
    ``Q`` the modal forces; ``n`` includes ``ω_i² q_i`` and the damping.

    Parameters
    ----------
    terms : BodyTerms
    q : (ν,)
    speeds : (6+ν,)
        ``u = (v, ω, q̇)``.
    """
    q = _rows(q, terms.n_modes)
    u = _rows(speeds, terms.n_speeds)
    return _velocity_terms(terms, q, u, _configuration(terms, q))[0][0]


def mass_and_right_hand_side(
    terms: BodyTerms, q, speeds, *, force=None, torque=None, modal_force=None
) -> tuple[np.ndarray, np.ndarray]:
    """``(M(q), f(q, u))`` of ``M(q) u̇ = f`` at one state.

    Parameters
    ----------
    terms : BodyTerms
    q : (ν,) modal coordinates
    speeds : (6+ν,) ``(v, ω, q̇)``
    force : (3,) or None
        Resultant external force on the body [force], B components.
    torque : (3,) or None
        Resultant external torque about O [force·length], B components.
    modal_force : (ν,) or None
        Generalized modal forces ``Φᵀ f_ext``.

    Returns
    -------
    M : (6+ν, 6+ν)
    f : (6+ν,)
    """
    gen = _generalized_forces(terms, force, torque, modal_force)
    m, f = mass_and_right_hand_side_batch(
        terms, _rows(q, terms.n_modes), _rows(speeds, terms.n_speeds), generalized_forces=gen
    )
    return m[0], f[0]


def right_hand_side(
    terms: BodyTerms, q, speeds, *, force=None, torque=None, modal_force=None
) -> np.ndarray:
    """``f(q, u) = (F, τ_O, Q) − n(q, u)`` so that ``M(q) u̇ = f``, (6+ν,).

    Parameters as :func:`mass_and_right_hand_side`.
    """
    gen = _generalized_forces(terms, force, torque, modal_force)
    n_qu = velocity_terms(terms, q, speeds)
    return -n_qu if gen is None else gen - n_qu


def speed_derivatives(
    terms: BodyTerms, q, speeds, *, force=None, torque=None, modal_force=None
) -> np.ndarray:
    """``u̇ = M(q)⁻¹ f(q, u)`` for a body free of constraints, (6+ν,)."""
    m, f = mass_and_right_hand_side(
        terms, q, speeds, force=force, torque=torque, modal_force=modal_force
    )
    return np.linalg.solve(m, f)


def kinetic_energy(terms: BodyTerms, q, speeds) -> float:
    """``T = ½ uᵀ M(q) u`` [force·length] (T is exactly quadratic in u)."""
    u = np.asarray(speeds, dtype=float)
    return float(0.5 * u @ mass_matrix(terms, q) @ u)


def strain_energy(terms: BodyTerms, q) -> float:
    """``½ Σ ω_i² q_i²`` [force·length]."""
    q = np.asarray(q, dtype=float)
    return float(0.5 * np.sum(terms.stiffness * q * q))


def momenta(terms: BodyTerms, q, speeds) -> tuple[np.ndarray, np.ndarray]:
    """Linear momentum and angular momentum about O, B components.

    Returns
    -------
    linear : (3,)  [mass·length/time]
    angular : (3,)  [mass·length²/time], about O
    """
    mu = mass_matrix(terms, q) @ np.asarray(speeds, dtype=float)
    return mu[0:3], mu[3:6]


def prescribed_modal_system(
    terms: BodyTerms, state: FrameState, modal_force=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients of ``q̈ + G q̇ + K q = r`` for prescribed motion of B at one instant.

    Parameters
    ----------
    terms : BodyTerms
    state : FrameState
        Motion of B at the instant.
    modal_force : (ν,) or None
        External modal forces ``Q``.

    Returns
    -------
    G : (ν, ν)  [1/time]
    K : (ν, ν)  [1/time²]
    r : (ν,)
    """
    forces = None if modal_force is None else _rows(modal_force, terms.n_modes)
    g, k, r = prescribed_modal_system_batch(terms, _history_of(state), forces)
    return g[0], k[0], r[0]


def prescribed_modal_accelerations(
    terms: BodyTerms, state: FrameState, q, qdot, modal_force=None
) -> np.ndarray:
    """``q̈`` of the modal equations for prescribed motion of B, (ν,)."""
    g, k, r = prescribed_modal_system(terms, state, modal_force)
    return r - g @ np.asarray(qdot, dtype=float) - k @ np.asarray(q, dtype=float)


def frame_outputs(
    terms: BodyTerms, state: FrameState, q, qdot, qddot, *, force=None, torque=None
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """Hub loads, kinetic energy and momenta for prescribed motion of B at one instant.

    Parameters
    ----------
    terms : BodyTerms
    state : FrameState
    q, qdot, qddot : (ν,) arrays
    force, torque : (3,) or None
        External loads also acting (the support supplies the rest).

    Returns
    -------
    hub_force : (3,)  [force], on the body at O
    hub_torque : (3,)  [force·length], about O
    kinetic : float  [force·length]
    linear_momentum : (3,)
    angular_momentum : (3,)  about O
    """
    nu = terms.n_modes
    hub_f, hub_t, kinetic, lin, ang = frame_outputs_batch(
        terms,
        _history_of(state),
        _rows(q, nu),
        _rows(qdot, nu),
        _rows(qddot, nu),
        force=force,
        torque=torque,
    )
    return hub_f[0], hub_t[0], float(kinetic[0]), lin[0], ang[0]


def hub_loads(
    terms: BodyTerms, state: FrameState, q, qdot, qddot, *, force=None, torque=None
) -> tuple[np.ndarray, np.ndarray]:
    """Support loads that drive the prescribed motion of B (rows 1–6 of Eq. 39).

    Parameters
    ----------
    terms : BodyTerms
    state : FrameState
    q, qdot, qddot : (ν,) arrays
    force, torque : (3,) or None
        External loads also acting (the support supplies the rest).

    Returns
    -------
    hub_force : (3,)
        Force the support applies to the body at O [force], B components.
    hub_torque : (3,)
        Torque the support applies about O [force·length], B components.
    """
    hub_f, hub_t, _, _, _ = frame_outputs(terms, state, q, qdot, qddot, force=force, torque=torque)
    return hub_f, hub_t
