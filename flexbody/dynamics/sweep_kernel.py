"""The generalized-α step loop for many prescribed-motion scenes of one body at once.

A parameter sweep (:mod:`flexbody.dynamics.sweep`) runs B scenes that share the body,
the modes, the theory, the time grid and ρ∞ and differ in their motion (and damping).
Every time dependence of their modal systems ``q̈ + G q̇ + K q = r``
(:func:`flexbody.dynamics.equations.prescribed_modal_system_terms`) is a linear
function of twelve monomials of the frame's motion,
``μ = (a0₁, a0₂, a0₃, α₁, α₂, α₃, ω₁², ω₂², ω₃², ω₁ω₂, ω₂ω₃, ω₃ω₁)`` (the A_k of the 21
unit load sets and the D_ab of the centrifugal softening are sums of them), and G of
the three ω_a::

    G_n,s = diag(g_diag[:, s]) + Σ_a ω_a(t_n, s) g_frame[a],
    K_n,s = k_const + Σ_m μ_m(t_n, s) k_frame[m],
    r_n,s = Σ_m μ_m(t_n, s) r_frame[m],

with constant ν × ν matrices and ν-vectors formed once per body
(:func:`frame_bases`).  So the loop needs only the frame's motion at the steps'
balance times, ``(a0, α, ω)`` — nine numbers a step and scene — and forms the
coefficients, G, K and r itself; the monomials a batch never excites are skipped.  One
loop advances all scenes with the scene index innermost (contiguous: the compiler
vectorizes over scenes).  The step is the one of
:func:`flexbody.dynamics.step_kernel.generalized_alpha_steps` — the same balance, the
same Newmark updates — except that the ν × ν elimination runs without row exchanges,
which is what lets the scenes share one instruction stream.  ``L = (1−α_m) U +
(1−α_f)(γ h G + β h² K)`` has a positive definite symmetric part at any step the
resolution limit admits (``(1−α_m) U`` plus ``β h² K``, whose negative part is at most
``β h² Ω²``, and the damping; G's spin part is skew), so Gaussian elimination without
pivoting does not break down and is backward stable.  A scene whose pivot nevertheless
falls below :data:`PIVOT_FLOOR` × (1 − α_m) is flagged, and the caller runs it alone on
the pivoting kernel.  G, K and r are those of the single-run path regrouped (the same
sums in another order), so answers equal the single-scene loops to round-off (tested).

:func:`batched_frame_steps` is plain Python in numba's subset and the specification of
two compiled versions, resolved as the single-scene loop's
(:mod:`flexbody.dynamics.step_kernel`): :func:`compiled_batched_steps` returns the C one
of the extension ``flexbody.dynamics._compiled_loops`` (``_compiled_loops.c``: the same
operations in the same order, built ahead of time by ``pip install`` where a C compiler is
present; it loads in about a millisecond; ``FLEXBODY_NO_COMPILED`` disables it), else the
numba one (``cache=True``; ``FLEXBODY_NO_NUMBA`` disables it), else None (the sweep then
runs each scene on the single-scene loops).  Both equal the plain-Python function bit for
bit on this hardware (tested to 1e-13 relative).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .step_kernel import DISABLE_ENV, c_loops

__all__ = [
    "PIVOT_FLOOR",
    "N_MONOMIALS",
    "FrameBases",
    "frame_bases",
    "frame_table",
    "motion_frame_table",
    "monomials",
    "spin_up_tables",
    "active_monomials",
    "fill_pattern",
    "batched_frame_steps",
    "compiled_batched_steps",
    "numba_batched_steps",
    "compiled_batched_loop",
]

#: A pivot below this fraction of ``1 − α_m`` (the identity part of L) flags the scene.
PIVOT_FLOOR = 1e-6
#: ``a0 (3), α (3), ω₁², ω₂², ω₃², ω₁ω₂, ω₂ω₃, ω₃ω₁``.
N_MONOMIALS = 12
#: The unit states whose systems give the bases: (velocity rate, α, ω) rows.
_PAIRS = ((0, 1), (1, 2), (2, 0))

_COMPILED: list = []


@dataclass(frozen=True, eq=False)
class FrameBases:
    """The constant parts of one body's prescribed-motion modal system, by monomial.

    Attributes
    ----------
    g_frame : (3, ν, ν)
        ``G = diag(2 ζ ω) + Σ_a ω_a g_frame[a]`` [1/time per rad/time].
    k_const : (ν, ν)
        ``diag(ω_i²)`` [1/time²].
    k_frame : (12, ν, ν)
        ``K − k_const = Σ_m μ_m k_frame[m]``.
    r_frame : (12, ν)
        ``r = Σ_m μ_m r_frame[m]``.
    """

    g_frame: np.ndarray
    k_const: np.ndarray
    k_frame: np.ndarray
    r_frame: np.ndarray


def frame_bases(terms) -> FrameBases:
    """:class:`FrameBases` of ``terms`` (:class:`flexbody.dynamics.equations.BodyTerms`).

    The coefficient columns of :func:`~flexbody.dynamics.equations.
    prescribed_modal_system_terms` (``prune=False``) are evaluated at unit states — each
    monomial alone, the products ω_a ω_b from (e_a + e_b) less the two squares — where
    they are small integers, exactly; the bases are those integer combinations of the
    constant matrices.
    """
    from .equations import prescribed_modal_system_terms
    from .kinematics import FrameHistory

    n = 1 + 9 + len(_PAIRS)
    rate = np.zeros((n, 3))
    alpha = np.zeros((n, 3))
    omega = np.zeros((n, 3))
    for i in range(3):
        rate[1 + i, i] = 1.0
        alpha[4 + i, i] = 1.0
        omega[7 + i, i] = 1.0
    for p, (a, b) in enumerate(_PAIRS):
        omega[10 + p, a] = omega[10 + p, b] = 1.0
    system = prescribed_modal_system_terms(
        terms, FrameHistory(np.zeros((n, 3)), rate, omega, alpha), prune=False
    )
    coef = system.k_coef - system.k_coef[0]
    r = system.r - system.r[0]
    for p, (a, b) in enumerate(_PAIRS):  # ω_a ω_b = |e_a + e_b|-state less the two squares
        coef[10 + p] -= coef[7 + a] + coef[7 + b]
        r[10 + p] -= r[7 + a] + r[7 + b]
    nu = terms.n_modes
    basis = system.k_basis.reshape(-1, nu * nu)
    k_frame = (coef[1:] @ basis).reshape(N_MONOMIALS, nu, nu)
    g_frame = (system.g_coef[7:10] @ system.g_basis.reshape(-1, nu * nu)).reshape(3, nu, nu)
    return FrameBases(
        g_frame=np.ascontiguousarray(g_frame),
        k_const=np.ascontiguousarray(system.k_const),
        k_frame=np.ascontiguousarray(k_frame),
        r_frame=np.ascontiguousarray(r[1:]),
    )


def frame_table(histories) -> np.ndarray:
    """(m, 9, B) ``(a0, α, ω)`` of B frame histories of m instants each (scene last)."""
    rows = np.empty((len(histories), len(histories[0]), 9))
    for s, h in enumerate(histories):
        rows[s, :, 0:3] = h.origin_acceleration
        rows[s, :, 3:6] = h.angular_acceleration
        rows[s, :, 6:9] = h.angular_velocity
    return np.ascontiguousarray(rows.transpose(1, 2, 0))


def monomials(frames: np.ndarray) -> np.ndarray:
    """(..., 12) ``μ`` of (..., 9) ``(a0, α, ω)`` (the loop forms them alike)."""
    f = np.asarray(frames, dtype=float)
    w = f[..., 6:9]
    pairs = [w[..., a] * w[..., b] for a, b in _PAIRS]
    return np.concatenate([f[..., :6], w * w, np.stack(pairs, axis=-1)], axis=-1)


def motion_frame_table(motions, times: np.ndarray) -> np.ndarray:
    """(m, 9, B) ``(a0, α, ω)`` of B prescribed motions at the m ``times``.

    ``frame_table([frame_history(motion, times) for motion in motions])``, with the
    transcendental part of Eq. 1 — ``t − T/(2π) sin(2πt/T)`` and ``1 − cos(2πt/T)`` —
    evaluated once per rise time T for all spin-ups of the batch and the rest of
    :meth:`flexbody.dynamics.motion.SpinUp.states` per motion: the same operations on the
    same numbers, so the same table bit for bit (tested).
    """
    from .kinematics import frame_history
    from .motion import SpinUp

    t = np.asarray(times, dtype=float).reshape(-1)
    rows = np.empty((len(motions), t.shape[0], 9))
    shared: dict[float, tuple] = {}
    for s, motion in enumerate(motions):
        if type(motion) is not SpinUp:
            h = frame_history(motion, t)
            rows[s, :, 0:3] = h.origin_acceleration
            rows[s, :, 3:6] = h.angular_acceleration
            rows[s, :, 6:9] = h.angular_velocity
            continue
        big_t, big_omega = float(motion.rise_time), float(motion.final_rate)
        if big_t not in shared:
            phase = 2.0 * np.pi * t / big_t
            shared[big_t] = (
                (t > 0.0) & (t < big_t),
                t >= big_t,
                t - big_t / (2.0 * np.pi) * np.sin(phase),
                1.0 - np.cos(phase),
            )
        inside, after, ramp, bump = shared[big_t]
        rate = np.where(inside, big_omega / big_t * ramp, 0.0)
        rate = np.where(after, big_omega, rate)
        rate_dot = np.where(inside, big_omega / big_t * bump, 0.0)
        rows[s, :, 0:3] = 0.0  # O fixed in N
        rows[s, :, 3:6] = rate_dot[:, None] * motion.axis
        rows[s, :, 6:9] = rate[:, None] * motion.axis
    return np.ascontiguousarray(rows.transpose(1, 2, 0))


def spin_up_tables(motions, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(spin, spin_group, spin_phase)`` of :func:`batched_frame_steps` for B spin-ups
    (:class:`flexbody.dynamics.motion.SpinUp`) at the m ``times``: the transcendental
    part of Eq. 1 once per rise time, the operations of ``SpinUp.states`` on it in the
    loop — the same numbers as :func:`motion_frame_table` bit for bit (tested)."""
    t = np.asarray(times, dtype=float).reshape(-1)
    spin = np.empty((len(motions), 5))
    group = np.empty(len(motions), dtype=np.int64)
    rises: dict[float, int] = {}
    for s, motion in enumerate(motions):
        big_t, big_omega = float(motion.rise_time), float(motion.final_rate)
        spin[s, :3] = motion.axis
        spin[s, 3] = big_omega
        spin[s, 4] = big_omega / big_t
        group[s] = rises.setdefault(big_t, len(rises))
    phase = np.empty((len(rises), 3, t.shape[0]))
    for big_t, g in rises.items():
        angle = 2.0 * np.pi * t / big_t
        phase[g, 0] = np.where((t > 0.0) & (t < big_t), 1.0, np.where(t >= big_t, 2.0, 0.0))
        phase[g, 1] = t - big_t / (2.0 * np.pi) * np.sin(angle)
        phase[g, 2] = 1.0 - np.cos(angle)
    return spin, group, phase


def active_monomials(bases: FrameBases, excited: np.ndarray) -> tuple[np.ndarray, ...]:
    """The monomials and rates the loop must form: ``(g_on, k_on, r_on)`` int arrays.

    ``excited`` (9,) bool says which of ``(a0, α, ω)`` are not zero somewhere in the
    batch; a monomial is kept when its factors are and its basis is not zero (leaving
    out one that is zero at every instant changes no sum).
    """
    on = np.zeros(N_MONOMIALS, dtype=bool)
    on[:6] = excited[:6]
    w = excited[6:9]
    on[6:9] = w
    for p, (a, b) in enumerate(_PAIRS):
        on[9 + p] = w[a] and w[b]
    k_on = np.flatnonzero(on & np.any(bases.k_frame != 0.0, axis=(1, 2)))
    r_on = np.flatnonzero(on & np.any(bases.r_frame != 0.0, axis=1))
    g_on = np.flatnonzero(w & np.any(bases.g_frame != 0.0, axis=(1, 2)))
    return g_on.astype(np.int64), k_on.astype(np.int64), r_on.astype(np.int64)


def fill_pattern(bases: FrameBases, g_on: np.ndarray, k_on: np.ndarray) -> np.ndarray:
    """(ν, ν) int64: 1 where L = (1−α_m) U + (1−α_f)(γ h G + β h² K) or its elimination
    without row exchanges can be non-zero, 0 where it is zero at every step.

    A body's modes often fall into groups that G and K never couple (the in-plane and
    out-of-plane bending of a beam spun about one axis): the loop skips those exact
    zeros, which changes no sum.
    """
    nu = bases.k_const.shape[0]
    nz = np.eye(nu, dtype=bool) | (bases.k_const != 0.0)
    if k_on.size:
        nz |= np.any(bases.k_frame[k_on] != 0.0, axis=0)
    if g_on.size:
        nz |= np.any(bases.g_frame[g_on] != 0.0, axis=0)
    for c in range(nu):  # fill-in of Gaussian elimination in this order
        rows = np.flatnonzero(nz[c + 1 :, c]) + c + 1
        if rows.size:
            nz[np.ix_(rows, np.arange(c + 1, nu))] |= nz[c, c + 1 :]
    return nz.astype(np.int64)


def batched_frame_steps(
    g_diag: np.ndarray,
    g_frame: np.ndarray,
    k_const: np.ndarray,
    k_frame: np.ndarray,
    r_frame: np.ndarray,
    g_on: np.ndarray,
    k_on: np.ndarray,
    r_on: np.ndarray,
    pattern: np.ndarray,
    frames: np.ndarray,
    spin: np.ndarray,
    spin_group: np.ndarray,
    spin_phase: np.ndarray,
    h: np.ndarray,
    params: np.ndarray,
    x: np.ndarray,
    slot: np.ndarray,
    out: np.ndarray,
    flags: np.ndarray,
    reach: np.ndarray,
    star: np.ndarray,
    norm: float,
    bounds: np.ndarray,
) -> None:
    """Run m generalized-α steps of B scenes from their states ``x``.

    Parameters
    ----------
    g_diag : (ν, B) array
        Constant diagonal of G per scene (modal damping ``2 ζ ω_i``) [1/time].
    g_frame, k_const, k_frame, r_frame : arrays
        :class:`FrameBases` of the body and theory.
    g_on, k_on, r_on : int arrays
        The rates and monomials to form (:func:`active_monomials`).
    pattern : (ν, ν) int array
        :func:`fill_pattern` of them: entries of L that stay zero are skipped.
    frames : (m, 9, B) array
        ``(a0, α, ω)`` of each scene at the steps' balance times ``t_{n+1−α_f}``
        [length/time², rad/time², rad/time] (:func:`frame_table`); unread (any (1, 9, B)
        array) when ``spin`` has rows.
    spin : (B, 5) or (0, 5) array
        Spin-ups (Eq. 1): ``(axis₁, axis₂, axis₃, Ω, Ω/T)`` of each scene, whose frames
        the loop then forms itself (:func:`spin_up_tables`).
    spin_group : (B,) int array
        Row of ``spin_phase`` of each scene's rise time.
    spin_phase : (G, 3, m) array
        Per rise time: where the step lies (0 not after the start, 1 inside the rise, 2
        after it), ``t − T/(2π) sin(2πt/T)`` and ``1 − cos(2πt/T)`` at the balance times.
    h : (m,) array
        Step sizes [time] (shared by the scenes).
    params : (4,) array
        ``(α_m, α_f, γ, β)``.
    x : (3ν, B) array
        States ``(q, q̇, q̈)`` before the first step; overwritten with those after the last.
    slot : (m,) int array
        Row of ``out`` that receives the coordinates after step j, or −1 (not kept).
    out : (B, rows, ν) array
        Kept modal coordinates q (written in place; each scene's contiguous).
    flags : (B,) int array
        Set to 1 for a scene whose elimination met a pivot below
        :data:`PIVOT_FLOOR` × (1 − α_m) (its results must be recomputed).
    reach, star, norm : (ν,), (3, ν) arrays and float
        The bounds of the largest nodal deflection
        (:class:`flexbody.dynamics.sweep_deflection.DeflectionBounds`).
    bounds : (B, rows, 3) array
        Written at the kept samples: the upper bound ``min(norm ‖q‖, Σ|q_i| reach_i)``
        (inf where q is not finite), the lower bound ``|star q|`` [length] and 1.0 where
        every coordinate is finite, else 0.0.
    """
    nu = k_const.shape[0]
    nb = x.shape[1]
    m = h.shape[0]
    ng = g_on.shape[0]
    am = params[0]
    af = params[1]
    gamma = params[2]
    beta = params[3]
    floor = PIVOT_FLOOR * (1.0 - am)
    mu = np.empty((N_MONOMIALS, nb))
    fr = np.empty((9, nb))
    lhs = np.zeros((nu, nu, nb))
    rhs = np.empty((nu, nb))
    qf = np.empty((nu, nb))
    vf = np.empty((nu, nb))
    kv = np.empty(nb)
    gv = np.empty(nb)
    fv = np.empty(nb)
    inv = np.empty(nb)
    for j in range(m):
        hj = h[j]
        c_q = hj * hj * (0.5 - beta)
        c_v = hj * (1.0 - gamma)
        lg = (1.0 - af) * gamma * hj
        lk = (1.0 - af) * beta * hj * hj
        bh2 = beta * hj * hj
        gh = gamma * hj
        if spin.shape[0] > 0:  # Eq. 1, as SpinUp.states evaluates it
            for s in range(nb):
                g = spin_group[s]
                where = spin_phase[g, 0, j]
                rate = 0.0
                rate_dot = 0.0
                if where == 1.0:
                    rate = spin[s, 4] * spin_phase[g, 1, j]
                    rate_dot = spin[s, 4] * spin_phase[g, 2, j]
                elif where == 2.0:
                    rate = spin[s, 3]
                for c in range(3):
                    fr[c, s] = 0.0
                    fr[3 + c, s] = rate_dot * spin[s, c]
                    fr[6 + c, s] = rate * spin[s, c]
        else:
            for c in range(9):
                for s in range(nb):
                    fr[c, s] = frames[j, c, s]
        for c in range(6):
            for s in range(nb):
                mu[c, s] = fr[c, s]
        for s in range(nb):
            w0 = fr[6, s]
            w1 = fr[7, s]
            w2 = fr[8, s]
            mu[6, s] = w0 * w0
            mu[7, s] = w1 * w1
            mu[8, s] = w2 * w2
            mu[9, s] = w0 * w1
            mu[10, s] = w1 * w2
            mu[11, s] = w2 * w0
        for i in range(nu):
            for s in range(nb):
                vi = x[nu + i, s]
                ai = x[2 * nu + i, s]
                qf[i, s] = x[i, s] + (1.0 - af) * (hj * vi + c_q * ai)
                vf[i, s] = vi + (1.0 - af) * c_v * ai
        for a in range(nu):
            for s in range(nb):
                rhs[a, s] = 0.0
            for n in range(r_on.shape[0]):
                mono = r_on[n]
                ra = r_frame[mono, a]
                for s in range(nb):
                    rhs[a, s] += mu[mono, s] * ra
            for s in range(nb):
                rhs[a, s] -= am * x[2 * nu + a, s]
            for b in range(nu):
                if pattern[a, b] == 0:
                    continue
                k0 = k_const[a, b]
                for s in range(nb):
                    kv[s] = k0
                for n in range(k_on.shape[0]):
                    mono = k_on[n]
                    basis = k_frame[mono, a, b]
                    if basis != 0.0:
                        for s in range(nb):
                            kv[s] += mu[mono, s] * basis
                if ng == 0 and a != b:  # G is zero here: L and the balance need K only
                    for s in range(nb):
                        lhs[a, b, s] = lk * kv[s]
                        rhs[a, s] -= kv[s] * qf[b, s]
                    continue
                if a == b:
                    for s in range(nb):
                        gv[s] = g_diag[a, s]
                else:
                    for s in range(nb):
                        gv[s] = 0.0
                for n in range(ng):
                    rate = g_on[n]
                    basis = g_frame[rate, a, b]
                    if basis != 0.0:
                        for s in range(nb):
                            gv[s] += fr[6 + rate, s] * basis
                for s in range(nb):
                    lhs[a, b, s] = lg * gv[s] + lk * kv[s]
                    rhs[a, s] -= kv[s] * qf[b, s] + gv[s] * vf[b, s]
            for s in range(nb):
                lhs[a, a, s] += 1.0 - am
        # Gaussian elimination without row exchanges, all scenes at once
        for c in range(nu):
            for s in range(nb):
                piv = lhs[c, c, s]
                if abs(piv) < floor:
                    flags[s] = 1
                inv[s] = 1.0 / piv
            for i in range(c + 1, nu):
                if pattern[i, c] == 0:
                    continue
                for s in range(nb):
                    fv[s] = lhs[i, c, s] * inv[s]
                for b in range(c + 1, nu):
                    if pattern[c, b] != 0:
                        for s in range(nb):
                            lhs[i, b, s] -= fv[s] * lhs[c, b, s]
                for s in range(nb):
                    rhs[i, s] -= fv[s] * rhs[c, s]
        for c in range(nu - 1, -1, -1):
            for b in range(c + 1, nu):
                if pattern[c, b] != 0:
                    for s in range(nb):
                        rhs[c, s] -= lhs[c, b, s] * rhs[b, s]
            for s in range(nb):
                rhs[c, s] = rhs[c, s] / lhs[c, c, s]
        for i in range(nu):
            for s in range(nb):
                qi = x[i, s]
                vi = x[nu + i, s]
                ai = x[2 * nu + i, s]
                anew = rhs[i, s]
                x[i, s] = qi + hj * vi + c_q * ai + bh2 * anew
                x[nu + i, s] = vi + c_v * ai + gh * anew
                x[2 * nu + i, s] = anew
        row = slot[j]
        if row >= 0:
            for s in range(nb):
                squares = 0.0
                spread = 0.0
                finite = 1.0
                for i in range(nu):
                    v = x[i, s]
                    out[s, row, i] = v
                    squares += v * v
                    spread += abs(v) * reach[i]
                    if not np.isfinite(v):
                        finite = 0.0
                tip = 0.0
                for c in range(3):
                    u = 0.0
                    for i in range(nu):
                        u += star[c, i] * x[i, s]
                    tip += u * u
                upper = min(norm * np.sqrt(squares), spread)
                bounds[s, row, 0] = upper if finite != 0.0 else np.inf
                bounds[s, row, 1] = np.sqrt(tip)
                bounds[s, row, 2] = finite


def numba_batched_steps():
    """The numba-compiled :func:`batched_frame_steps`, or None.

    None when ``FLEXBODY_NO_NUMBA`` is set, numba does not import, or it fails to
    compile the kernel.
    """
    if os.environ.get(DISABLE_ENV, "") not in ("", "0"):
        return None
    if not _COMPILED:
        try:
            import numba
        except ImportError:
            _COMPILED.append(None)
        else:
            try:
                _COMPILED.append(
                    numba.njit(cache=True, nogil=True, error_model="numpy")(batched_frame_steps)
                )
            except Exception:  # noqa: BLE001 - any numba failure means: no batched kernel
                _COMPILED.append(None)
    return _COMPILED[0]


def compiled_batched_steps():
    """The compiled :func:`batched_frame_steps`: C where built, else numba, else None.

    None means the sweep runs each scene on the single-scene loops.  A sweep is long
    enough that numba's start-up (~0.4 s) pays, so numba is taken wherever it is the one
    there.
    """
    module = c_loops()
    if module is not None:
        return module.batched_frame_steps
    return numba_batched_steps()


def compiled_batched_loop() -> str | None:
    """Which loop :func:`compiled_batched_steps` gives: ``"c"``, ``"numba"`` or None."""
    if c_loops() is not None:
        return "c"
    return "numba" if numba_batched_steps() is not None else None
