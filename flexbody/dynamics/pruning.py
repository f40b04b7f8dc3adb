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
from .motion import PrescribedMotion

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
    _, coeff = load_coefficient_history(motion, t_end, n_samples)
    return active_from_coefficients(coeff, rel_tol=rel_tol)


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
