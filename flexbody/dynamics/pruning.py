"""Which of the 21 unit load sets a prescribed motion can excite (issue: model no more
than a scene needs).

``A_k(t)`` (docs/design.md §2) is evaluated on a dense sampling of the motion; a set
whose coefficient stays zero (to round-off) over the whole scene contributes
nothing to ``Σ A_k S⁽ᵏ⁾`` and need not be computed.  A planar spin about b3 with O
fixed, for instance, excites only D_11, D_21, D_12 and D_22 (4 of 12 force sets).
"""

from __future__ import annotations

import numpy as np

from flexbody.core.model import (
    LOAD_SET_NAMES,
    N_LOAD_SETS,
    STATUS_COMPUTED,
    FlexibleBodyModel,
    status_is_exact_zero,
)

from .kinematics import frame_history, load_coefficients, motion_sample_times
from .motion import PrescribedMotion, SpinUp

__all__ = [
    "load_coefficient_history",
    "active_load_sets",
    "active_from_coefficients",
    "missing_load_sets",
]


def load_coefficient_history(
    motion: PrescribedMotion, t_end: float, n_samples: int = 4001
) -> tuple[np.ndarray, np.ndarray]:
    """``A_k`` at ``n_samples`` times in [0, t_end] (plus a table's own sample times).

    Returns
    -------
    times : (m,)
    coefficients : (m, 21)
    """
    times = motion_sample_times(motion, t_end, n_samples)
    hist = frame_history(motion, times)  # vectorized for the built-in motions
    return times, load_coefficients(
        hist.angular_velocity, hist.angular_acceleration, hist.origin_acceleration
    )


def active_load_sets(
    motion: PrescribedMotion, t_end: float, *, rel_tol: float = 1e-12, n_samples: int = 4001
) -> np.ndarray:
    """(21,) bool: sets whose ``|A_k|`` exceeds ``rel_tol`` × the largest over the scene.

    Force sets (k ≤ 12) and couple sets (k ≥ 13) are scaled separately, since
    their coefficients have different units.  A free scene's motion
    (:class:`~flexbody.dynamics.free_scene_file.FreeMotion`, B's motion an unknown of
    the run) says which sets its held DOFs allow (``possible_load_sets()``).
    """
    possible = getattr(motion, "possible_load_sets", None)
    if callable(possible):
        return possible()
    if type(motion) is SpinUp:
        decided = _spin_up_active(motion, t_end, rel_tol, n_samples)
        if decided is not None:
            return decided
    _, coeff = load_coefficient_history(motion, t_end, n_samples)
    return active_from_coefficients(coeff, rel_tol=rel_tol)


#: (a, b) of the couple sets A16..A18 (ω_a ω_b) and of A19..A21 (ω_a² − ω_b²).
_PAIRS = ((0, 1), (1, 2), (2, 0))


def _spin_up_active(
    motion: SpinUp, t_end: float, rel_tol: float, n_samples: int
) -> np.ndarray | None:
    """:func:`active_load_sets` of a spin-up from its rate alone, or None where unsure.

    About a fixed unit axis a, ω = ρ(t) a and α = ρ̇(t) a with O fixed, so every A_k is
    ``ρ̇ s_k + ρ² p_k`` with constants of the axis: ``D = ρ̇ [a×] + ρ² (a aᵀ − U)`` and the
    couple sets ``ρ̇ a_i``, ``ρ² a_a a_b``, ``ρ² (a_a² − a_b²)``; a0 is zero.  On the same
    samples as the sampled verdict, the peaks ``max_t |ρ̇ s_k + ρ² p_k|`` are those of the
    sampled A_k up to rounding: |error| ≤ 64 ε (max|ρ̇| |s_k| + max ρ² |p_k|) (a few
    roundings a sample, taken 16× over).  A set is decided where its peak lies farther than
    that (and 1e-6 of the threshold for the block's own scale) from the threshold
    ``rel_tol`` × the block's largest peak; a set whose A_k is zero by the axis alone (a
    component exactly 0, or ``|a_a| = |a_b|``) is zero in the sampled A_k too, exactly.
    Any set left undecided returns None: the caller samples the A_k (the same verdict,
    ~1 ms more).  4× cheaper than sampling the A_k; tested to agree on random axes, rates
    and rise times, degenerate ones among them.
    """
    times = motion_sample_times(motion, t_end, n_samples)
    hist = motion.states(times)
    rate = hist.angular_velocity @ motion.axis  # ρ (ω = ρ a, |a| = 1)
    rate_dot = hist.angular_acceleration @ motion.axis
    a = np.asarray(motion.axis, dtype=float)
    zero = a == 0.0
    s = np.zeros(N_LOAD_SETS)
    p = np.zeros(N_LOAD_SETS)
    structural = np.zeros(N_LOAD_SETS, dtype=bool)  # A_k ≡ 0 by the axis alone
    structural[0:3] = True  # a0 = 0
    skew = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    for j in range(3):  # A_{4+3j+i} = D_ij
        for i in range(3):
            k = 3 + 3 * j + i
            s[k] = skew[i, j]
            if i == j:
                others = [c for c in range(3) if c != i]
                p[k] = -(a[others[0]] ** 2 + a[others[1]] ** 2)
                structural[k] = bool(zero[others[0]] and zero[others[1]])
            else:
                c = 3 - i - j
                p[k] = a[i] * a[j]
                structural[k] = bool(zero[c] and (zero[i] or zero[j]))
    for i in range(3):  # α_i
        s[12 + i] = a[i]
        structural[12 + i] = bool(zero[i])
    for n, (i, j) in enumerate(_PAIRS):
        p[15 + n] = a[i] * a[j]  # ω_i ω_j
        structural[15 + n] = bool(zero[i] or zero[j])
        p[18 + n] = a[i] * a[i] - a[j] * a[j]  # ω_i² − ω_j²
        structural[18 + n] = bool(abs(a[i]) == abs(a[j]))
    squared = rate * rate
    dot_peak, squared_peak = float(np.abs(rate_dot).max()), float(squared.max())
    # a set with one term peaks where that term does; only the mixed ones need the samples
    peaks = dot_peak * np.abs(s) + squared_peak * np.abs(p)
    mixed = np.flatnonzero((s != 0.0) & (p != 0.0) & ~structural)
    if mixed.size:
        both = np.outer(rate_dot, s[mixed]) + np.outer(squared, p[mixed])
        peaks[mixed] = np.abs(both).max(axis=0)
    peaks[structural] = 0.0
    eps = np.finfo(float).eps
    margin = 64.0 * eps * (dot_peak * np.abs(s) + squared_peak * np.abs(p))
    active = np.zeros(N_LOAD_SETS, dtype=bool)
    for block in (slice(0, 3), slice(3, 12), slice(12, 21)):
        scale = peaks[block].max()
        if scale == 0.0:
            if np.any(~structural[block]) and np.any(margin[block] > 0.0):
                return None  # all below rounding: let the samples say
            continue
        limit = rel_tol * scale
        doubt = margin[block] + 1e-6 * limit
        here = peaks[block]
        sure = structural[block] | (np.abs(here - limit) > doubt)
        if not np.all(sure):
            return None
        active[block] = ~structural[block] & (here > limit)
    return active


def active_from_coefficients(coefficients: np.ndarray, *, rel_tol: float = 1e-12) -> np.ndarray:
    """(21,) bool from a sampled history ``coefficients`` (m, 21) of the A_k."""
    peak = np.abs(coefficients).max(axis=0)
    active = np.zeros(N_LOAD_SETS, dtype=bool)
    for block in (slice(0, 3), slice(3, 12), slice(12, 21)):
        scale = peak[block].max()
        if scale > 0:
            active[block] = peak[block] > rel_tol * scale
    # translation (a0) and rotation (D) sets have different units: a set is active
    # if its own block says so; a0 alone is compared with its own block above.
    return active


def missing_load_sets(model: FlexibleBodyModel, active: np.ndarray) -> list[str]:
    """Names of sets the motion excites but the model does not hold.

    Sets whose status says they are exactly zero by the theory (no rotational
    inertia, or rotatory inertia neglected by Eq. 42) are not missing.
    """
    missing = []
    for k in np.nonzero(active)[0]:
        status = model.load_set_status[k]
        if status != STATUS_COMPUTED and not status_is_exact_zero(status):
            missing.append(f"{LOAD_SET_NAMES[k]} ({status})")
    return missing
