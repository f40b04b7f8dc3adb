"""Validity verdicts of a scene run: is the answer inside the theory's range?

The present theory is a linear modal model, first order in the geometric
stiffness (docs/design.md §8, ``docs/validity.md``).  Its answer means something
while the spin stays below the model's own instability, the deflection stays
small against the body's size and the modes carry the quasi-static response of
the excited load sets.  Each check is a pure function over arrays; the
:func:`assess_scene_run` hook applies them all to one scene run:

- **Campbell crossings** (from the scene alone, :func:`scene_campbell_checks`,
  before a run): the lowest steady spin about the scene's peak-spin axis at
  which a frequency of :func:`flexbody.dynamics.campbell.campbell_frequencies` reaches
  zero, per theory, against the scene's peak spin.
- **Divergence**: the largest nodal deflection becomes non-finite or exceeds
  :data:`DIVERGENCE_MULTIPLE` × the body's size; the time it first exceeded
  the body's size is reported.
- **Deflection range**: the peak nodal deflection against
  :data:`RANGE_FRACTION` × the body's size (from the full-order comparison of
  ``docs/stability.md`` §4).
- **Truncation**: the energy-norm modal-truncation error of every excited load
  set, for the modes the scene uses, against the scene's tolerance.

The body's size L is the largest distance of a node from the clamp (the
longest cantilevered arm; nodes whose mode shapes all vanish are the clamp),
or the largest edge of the nodes' bounding box for a body without a clamp.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from flexbody.core.model import LOAD_SET_NAMES, FlexibleBodyModel

from .campbell import campbell_frequencies
from .kinematics import frame_history
from .point_range import clamped_mask, point_ranges
from .point_snap import clamped_points, far_snapped_points
from .scene_file import THEORY_PRESENT
from .second_order import second_order_rows
from .stiffening_limit import prestress_growth

__all__ = [
    "DIVERGENCE_MULTIPLE",
    "RANGE_FRACTION",
    "CAMPBELL_SEARCH_FACTOR",
    "STATUS_OK",
    "STATUS_WARNING",
    "STATUS_DIVERGED",
    "STATUS_UNCHECKED",
    "Check",
    "RunVerdicts",
    "body_size",
    "peak_spin",
    "campbell_crossing",
    "max_nodal_deflection",
    "divergence_check",
    "range_check",
    "point_checks",
    "scene_truncation_errors",
    "snap_checks",
    "truncation_check",
    "campbell_check",
    "scene_campbell_checks",
    "assess_scene_run",
    "format_verdicts",
    "write_verdicts",
    "primary_divergence_message",
    "quiet_divergence",
]

#: A response larger than this multiple of the body's size has diverged.  The
#: present theory's largest *bounded* response on the whole spin-up stability
#: map of ``docs/stability.md`` §1 (Ω ≤ 3 ω₁, T ≥ 0.5 P₁) is 1.82 L, so a
#: bounded linear answer stays well below 10 L, while an exponentially growing
#: one passes it a few e-folds after leaving the body's scale.
DIVERGENCE_MULTIPLE = 10.0
#: Range of the first-order theory: peak deflection ≤ this fraction of the
#: body's size.  Against the full-order FE (``docs/stability.md`` §4) the
#: present theory's error is 0.39 % of peak at 0.10 L, 1.40 % at 0.17 L and
#: 4.48 % at 0.33 L, error ≈ 0.42 (u/L)² (fit exponent 2.01): 0.15 L is where
#: it reaches 1 %, the project's default accuracy target.
RANGE_FRACTION = 0.15
#: Largest deflection of that comparison (u/L = 0.68, error 19 %): the fit is not
#: extrapolated beyond it.
_LARGEST_MEASURED = 0.68
#: Campbell crossings are searched up to this multiple of the scene's peak spin
#: (a crossing just above the peak is reported as a margin).
CAMPBELL_SEARCH_FACTOR = 2.0
#: A Campbell frequency below this fraction of the lowest natural frequency is
#: a zero (campbell.py reports a divergent mode, a real eigenvalue pair, as NaN).
_ZERO_FREQUENCY = 1e-6

STATUS_OK = "ok"
STATUS_WARNING = "warning"
STATUS_DIVERGED = "diverged"
STATUS_UNCHECKED = "not checked"


@dataclass(frozen=True)
class Check:
    """One verdict.

    Attributes
    ----------
    name : str
        ``"campbell"``, ``"divergence"``, ``"deflection_range"`` or ``"truncation"``.
    theory : str
        ``"present"``, ``"conventional"`` or ``"all"`` (truncation).
    status : str
        :data:`STATUS_OK`, :data:`STATUS_WARNING`, :data:`STATUS_DIVERGED` or
        :data:`STATUS_UNCHECKED`.
    message : str
        One line for the user: what was found and, where it matters, what to do.
    values : mapping of str to float, str, bool or 1-D array
        The numbers behind the verdict (stored in ``results.h5``), in model units.
    """

    name: str
    theory: str
    status: str
    message: str
    values: Mapping[str, object] = field(default_factory=dict)


@dataclass(frozen=True)
class RunVerdicts:
    """All verdicts of one scene run.

    Attributes
    ----------
    primary_theory : str
    body_size : float
        L [length].
    body_size_basis : str
        How L was measured (``"distance from the clamp"`` or ``"bounding box"``).
    checks : tuple of Check
    """

    primary_theory: str
    body_size: float
    body_size_basis: str
    checks: tuple[Check, ...]

    @property
    def primary_diverged(self) -> bool:
        """True if the primary theory's response diverged."""
        return primary_divergence_message(self) is not None

    @property
    def overall(self) -> str:
        """``"primary theory diverged"``, ``"warnings"`` or ``"valid"``.

        A divergence of the comparison theory alone is what ``compare = true``
        shows and does not make the run invalid; warnings about the
        comparison theory do not either.
        """
        if self.primary_diverged:
            return "primary theory diverged"
        for c in self.checks:
            if c.theory in (self.primary_theory, "all") and c.status == STATUS_WARNING:
                return "warnings"
        return "valid"


# ---------------------------------------------------------------- body size
def body_size(
    nodes: np.ndarray, phi: np.ndarray, psi: np.ndarray | None = None
) -> tuple[float, str]:
    """The body's size L: the longest distance of a node from the clamp.

    Parameters
    ----------
    nodes : (n, 3) ndarray
        Undeformed node coordinates [length].
    phi, psi : (n, 3, ν) ndarray
        Translational and rotational mode shapes; a node where every entry of
        both is zero (≤ 1e-12 × the largest) is clamped.

    Returns
    -------
    size : float
        Largest distance of any node from its nearest clamped node [length];
        without clamped nodes, the largest edge of the nodes' bounding box.
    basis : str
        ``"distance from the clamp"`` or ``"bounding box"``.
    """
    nodes = np.asarray(nodes, dtype=float)
    clamped = clamped_mask(phi, psi)
    extent = float(np.max(np.ptp(nodes, axis=0))) if nodes.size else 0.0
    if not np.any(clamped) or np.all(clamped):
        return extent, "bounding box"
    size = _largest_nearest_distance(nodes[~clamped], nodes[clamped])
    return (size, "distance from the clamp") if size > 0 else (extent, "bounding box")


#: Pairs of points up to which :func:`_largest_nearest_distance` compares every pair
#: directly (a few ms) rather than importing scipy for a k-d tree (0.03-0.07 s).
_DIRECT_PAIRS = 4_000_000


def _largest_nearest_distance(points: np.ndarray, targets: np.ndarray) -> float:
    """max over ``points`` (n, 3) of the distance to the nearest of ``targets`` (m, 3)."""
    if points.shape[0] * targets.shape[0] > _DIRECT_PAIRS:
        from scipy.spatial import cKDTree

        return float(np.max(cKDTree(targets).query(points)[0]))
    squared = np.zeros((points.shape[0], targets.shape[0]))
    for c in range(points.shape[1]):
        squared += np.subtract.outer(points[:, c], targets[:, c]) ** 2
    return float(np.sqrt(np.max(np.min(squared, axis=1))))


# ----------------------------------------------------------------- Campbell
def peak_spin(motion, duration: float, n_samples: int = 2001) -> tuple[float, np.ndarray]:
    """Largest spin rate of a prescribed motion over ``[0, duration]`` and its axis.

    Parameters
    ----------
    motion : object with ``state(t) -> FrameState``
    duration : float
        [time].
    n_samples : int
        Evenly spaced samples (plus a table's own sample times).

    Returns
    -------
    rate : float
        max |ω| [rad/time].
    axis : (3,) ndarray
        Unit vector of ω at that instant (b3 if the body never spins).
    """
    times = np.linspace(0.0, float(duration), int(n_samples))
    table_times = getattr(motion, "time", None)
    if table_times is not None:
        inside = table_times[(table_times >= 0) & (table_times <= duration)]
        times = np.unique(np.concatenate([times, inside]))
    w = np.asarray(frame_history(motion, times).angular_velocity, dtype=float)  # all at once
    rates = np.linalg.norm(w, axis=1)
    i = int(np.argmax(rates))
    if rates[i] == 0.0:
        return 0.0, np.array([0.0, 0.0, 1.0])
    return float(rates[i]), w[i] / rates[i]


def campbell_crossing(
    model: FlexibleBodyModel,
    spin_axis: np.ndarray,
    max_speed: float,
    *,
    motion_stiffness: bool,
    n_grid: int = 41,
    n_refine: int = 4,
) -> float:
    """Lowest steady spin at which a Campbell frequency reaches zero.

    Parameters
    ----------
    model : FlexibleBodyModel
    spin_axis : (3,)
        Spin axis in B.
    max_speed : float
        Search range (0, max_speed] [rad/time].
    motion_stiffness : bool
        Present (True) or conventional (False) theory.
    n_grid, n_refine : int
        Speeds per search grid; number of grids (each refines the bracket of
        the previous one by ``n_grid − 1``): resolution
        ``max_speed / (n_grid − 1)**n_refine``.

    Returns
    -------
    float
        The crossing speed Ω_c [rad/time] (upper end of the final bracket),
        or ``inf`` if no frequency reaches zero up to ``max_speed``.
    """
    positive = model.omega[model.omega > 0]
    if max_speed <= 0 or positive.size == 0:
        return float("inf")
    zero = _ZERO_FREQUENCY * float(positive.min())
    # modes already at zero frequency without spin (rigid-body modes) are no crossing
    at_rest = np.sum(model.omega <= zero)
    lo, hi = 0.0, float(max_speed)
    found = False
    for _ in range(int(n_refine)):
        speeds = np.linspace(lo, hi, int(n_grid))
        freq = campbell_frequencies(model, spin_axis, speeds, motion_stiffness=motion_stiffness)
        # a divergent mode has frequency NaN (0 in older campbell.py): "not above zero"
        at_zero = np.sum(~(freq > zero), axis=1)
        unstable = np.flatnonzero((at_zero > at_rest) & (speeds > 0))
        if unstable.size == 0:
            break
        found = True
        j = int(unstable[0])
        lo, hi = float(speeds[max(j - 1, 0)]), float(speeds[j])
    return hi if found else float("inf")


def campbell_check(
    model: FlexibleBodyModel,
    spin_axis: np.ndarray,
    peak: float,
    theory: str,
    primary: str,
    time_unit: str = "s",
    *,
    crossing: float | None = None,
) -> Check:
    """Verdict of one theory's Campbell crossing against the scene's peak spin ``peak``.

    Parameters
    ----------
    model : FlexibleBodyModel
        The modes the scene uses.
    spin_axis : (3,)
        Axis of the peak spin, B components.
    peak : float
        Peak spin rate [rad/time].
    theory, primary : str
        The theory checked and the scene's primary theory.
    time_unit : str
        For the message.
    crossing : float, optional
        The crossing speed when already known (:func:`campbell_crossing` searched up to
        at least :data:`CAMPBELL_SEARCH_FACTOR` × ``peak``; ``inf`` if none there): many
        scenes of one body share one search (:mod:`flexbody.dynamics.sweep`).
    """
    rate = f"rad/{time_unit}"
    axis = np.asarray(spin_axis, dtype=float)
    values: dict[str, object] = {"peak_spin": peak, "spin_axis": axis}
    if peak <= 0:
        return Check("campbell", theory, STATUS_OK, "no spin: no Campbell crossing", values)
    if crossing is None:
        crossing = campbell_crossing(
            model, axis, CAMPBELL_SEARCH_FACTOR * peak, motion_stiffness=theory == THEORY_PRESENT
        )
    elif crossing > CAMPBELL_SEARCH_FACTOR * peak:
        crossing = float("inf")  # beyond this scene's search range
    values["crossing_speed"] = crossing
    where = f"spin axis {_vec(axis)}"
    if not np.isfinite(crossing):
        text = (
            f"no frequency reaches zero up to {CAMPBELL_SEARCH_FACTOR:g} × the peak spin "
            f"{peak:.6g} {rate} ({where})"
        )
        return Check("campbell", theory, STATUS_OK, text, values)
    ratio = peak / crossing
    if crossing > peak:
        text = (
            f"a frequency reaches zero at Ω = {crossing:.6g} {rate}, "
            f"{1 / ratio:.3g} × the peak spin {peak:.6g} ({where}): not passed"
        )
        return Check("campbell", theory, STATUS_OK, text, values)
    text = (
        f"the scene passes a Campbell zero crossing: a frequency reaches zero at "
        f"Ω = {crossing:.6g} {rate}, below the peak spin {peak:.6g} ({ratio:.3g} ×; {where}); "
    )
    if theory == primary:
        text += "expect the response to diverge: this theory is unstable there"
    else:
        text += "the comparison theory is expected to diverge (what compare = true shows)"
    return Check("campbell", theory, STATUS_WARNING, text, values)


# --------------------------------------------------------------- deflection
def max_nodal_deflection(phi: np.ndarray, q: np.ndarray, max_block: int = 4_000_000) -> np.ndarray:
    """Largest elastic deflection over all nodes at every sample, ``max_n |φ_n q(t)|``.

    Parameters
    ----------
    phi : (n, 3, ν) ndarray
        Mode shapes at the nodes.
    q : (nt, ν) ndarray
        Modal coordinates (may hold inf/NaN after a divergence).
    max_block : int
        Entries per temporary block (memory bound).

    Returns
    -------
    (nt,) ndarray
        [length]; ``inf`` where any nodal deflection is not finite.
    """
    phi = np.asarray(phi, dtype=float)
    q = np.asarray(q, dtype=float)
    nt = q.shape[0]
    out = np.zeros(nt)
    block = max(1, int(max_block) // max(3 * nt, 1))
    with np.errstate(over="ignore", invalid="ignore"):
        for start in range(0, phi.shape[0], block):
            u = np.tensordot(q, phi[start : start + block], axes=([1], [2]))  # (t, p, c)
            u *= u
            norm = np.sqrt(u[:, :, 0] + u[:, :, 1] + u[:, :, 2])
            norm[~np.isfinite(norm)] = np.inf
            out = np.maximum(out, norm.max(axis=1, initial=0.0))
    out[~np.isfinite(q).all(axis=1)] = np.inf
    return out


def divergence_check(
    t: np.ndarray,
    deflection: np.ndarray,
    size: float,
    theory: str,
    primary: str,
    *,
    campbell: Check | None = None,
) -> Check:
    """Verdict on divergence of one theory's response.

    Parameters
    ----------
    t : (nt,) ndarray
        Output times [time].
    deflection : (nt,) ndarray
        :func:`max_nodal_deflection` [length].
    size : float
        The body's size L [length].
    theory, primary : str
        This run's theory and the scene's primary theory.
    campbell : Check, optional
        This theory's Campbell verdict: where it warns, an ``ok`` message says that the
        response may be growing (a crossing passed) although it stayed below the threshold.

    Returns
    -------
    Check
        ``diverged`` if the deflection becomes non-finite or exceeds
        :data:`DIVERGENCE_MULTIPLE` × L; ``values`` hold ``left_scale_time``
        (first time > L, NaN if never), ``nonfinite_time`` and the peak.  ``ok`` says only
        that the largest deflection stayed below the threshold: a single peak does not
        show that the response is bounded (one growing exponentially may not have reached
        10 L by the end of the run).
    """
    t = np.asarray(t, dtype=float)
    h = np.asarray(deflection, dtype=float)
    nonfinite = ~np.isfinite(h)
    with np.errstate(invalid="ignore"):
        outside = nonfinite | (h > size)
        beyond = nonfinite | (h > DIVERGENCE_MULTIPLE * size)
    left = float(t[np.argmax(outside)]) if np.any(outside) else float("nan")
    t_inf = float(t[np.argmax(nonfinite)]) if np.any(nonfinite) else float("nan")
    finite = h[~nonfinite]
    peak = float(finite.max()) if finite.size else float("nan")
    values = {
        "left_scale_time": left,
        "nonfinite_time": t_inf,
        "peak_finite_deflection": peak,
        "threshold": DIVERGENCE_MULTIPLE * size,
    }
    if not np.any(beyond):
        text = (
            f"below the divergence threshold {DIVERGENCE_MULTIPLE:g} L: largest deflection "
            f"{peak:.4g} = {peak / size:.3g} L (one peak, no proof of a bounded response)"
        )
        if campbell is not None and campbell.status == STATUS_WARNING:
            text += (
                "; the Campbell check warns (a zero crossing below the peak spin), so the "
                "response may be growing without having reached the threshold by the end of "
                "the run: see campbell"
            )
        return Check("divergence", theory, STATUS_OK, text, values)
    how = (
        f"not finite from t = {t_inf:.6g}"
        if np.any(nonfinite)
        else f"reached {peak:.3g} = {peak / size:.3g} L"
    )
    text = f"left the body's scale (|u| > L = {size:.4g}) at t = {left:.6g}, {how}"
    if theory == primary and theory == THEORY_PRESENT:
        text += (
            "; the results are meaningless past that time: keep the spin below the model's "
            "Campbell crossing (`flexbody campbell`) and check that the spin axis "
            "passes through the clamp (a part clamped off the axis is compressed by its own "
            "inertia field and buckles, docs/validity.md)"
        )
    elif theory == primary:
        text += (
            "; the results are meaningless past that time: use the present theory "
            "(motion_stiffness = true), whose motion stiffness removes this instability, or "
            "keep the spin below the Campbell crossing"
        )
    else:
        text += " (the comparison theory; the primary theory is judged on its own)"
    return Check("divergence", theory, STATUS_DIVERGED, text, values)


def range_check(t: np.ndarray, deflection: np.ndarray, size: float, theory: str) -> Check:
    """Verdict on the peak deflection against :data:`RANGE_FRACTION` × L."""
    h = np.asarray(deflection, dtype=float)
    finite = np.isfinite(h)
    values: dict[str, object] = {"limit": RANGE_FRACTION * size}
    if not np.any(finite):
        return Check("deflection_range", theory, STATUS_UNCHECKED, "no finite response", values)
    i = int(np.argmax(np.where(finite, h, -np.inf)))
    peak, ratio = float(h[i]), float(h[i]) / size
    values.update(peak_deflection=peak, peak_time=float(np.asarray(t)[i]), peak_fraction=ratio)
    if ratio <= RANGE_FRACTION:
        text = (
            f"peak deflection {peak:.4g} = {ratio:.3g} L, within the first-order range "
            f"{RANGE_FRACTION:g} L"
        )
        return Check("deflection_range", theory, STATUS_OK, text, values)
    if ratio <= _LARGEST_MEASURED:
        error = f"≈ 0.42 (u/L)² for a cantilever, ≈ {0.42 * ratio**2:.1%} here"
    else:
        error = f"19 % for a cantilever at {_LARGEST_MEASURED:g} L, the largest measured"
    text = (
        f"peak deflection {peak:.4g} = {ratio:.3g} L at t = {values['peak_time']:.6g} exceeds the "
        f"first-order theory's range {RANGE_FRACTION:g} L (error against the full-order FE "
        f"{error}; docs/validity.md): check with `flexbody reference SCENE.toml -o OUTDIR`"
    )
    return Check("deflection_range", theory, STATUS_WARNING, text, values)


# --------------------------------------------------------------- truncation
def scene_truncation_errors(
    omega: np.ndarray, modal_forcing: np.ndarray, stored_errors: np.ndarray, n_used: int
) -> np.ndarray:
    """Energy-norm truncation error of load sets for the first ``n_used`` modes.

    The modal model's quasi-static response to load set k is
    ``Σ_j φ_j p_j / ω_j²`` (``p = Φᵀ f⁽ᵏ⁾``), the K-orthogonal projection of
    the exact ``d = K⁻¹ f⁽ᵏ⁾``, so ``‖d‖²_K = S_n + e_n² ‖d‖²_K`` with
    ``S_n = Σ_{j≤n} p_j² / ω_j²``.  From the error ``e_ν`` stored for all ν
    modes of the model, ``e_n² = 1 − (1 − e_ν²) S_n / S_ν``.

    Parameters
    ----------
    omega : (ν,) ndarray
        The model file's natural frequencies [rad/time], all > 0.
    modal_forcing : (ν, m) ndarray
        ``Φᵀ f⁽ᵏ⁾`` of m load sets.
    stored_errors : (m,) ndarray
        ``e_ν`` of each set (NaN: no load on this body).
    n_used : int
        Modes the scene keeps (the first ``n_used``).

    Returns
    -------
    (m,) ndarray
        ``e_n`` in [0, 1]; NaN where ``stored_errors`` is NaN; ``e_ν`` itself where the
        set has no modal forcing (``S_ν = 0``: a zero static response, stored as 0, or one
        the modes miss entirely).
    """
    w2 = np.asarray(omega, dtype=float) ** 2
    p = np.asarray(modal_forcing, dtype=float)
    e_all = np.asarray(stored_errors, dtype=float)
    energy = p**2 / w2[:, None]
    s_all = energy.sum(axis=0)
    s_used = energy[: int(n_used)].sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        kept = np.where(s_all > 0, s_used / s_all, 0.0) * (1.0 - e_all**2)
    fewer = np.sqrt(np.clip(1.0 - kept, 0.0, 1.0))
    # no modal forcing at all: the stored error holds for any n (1: the modes miss the
    # whole response; 0: a zero static response, nothing to miss)
    fewer = np.where(s_all > 0, fewer, e_all)
    return np.where(np.isfinite(e_all), fewer, np.nan)


def truncation_check(
    names: Sequence[str], errors: np.ndarray, tolerance: float, n_used: int, n_available: int
) -> Check:
    """Verdict on the truncation errors ``errors`` of the excited sets ``names``."""
    errors = np.asarray(errors, dtype=float)
    values: dict[str, object] = {
        "load_sets": np.array(list(names), dtype=object),
        "errors": errors,
        "tolerance": float(tolerance),
    }
    if not len(names):
        return Check("truncation", "all", STATUS_OK, "no excited force load set", values)
    pairs = [(n, e) for n, e in zip(names, errors, strict=True) if np.isfinite(e)]
    listing = ", ".join(f"{n} {e:.2%}" for n, e in pairs)
    over = [n for n, e in pairs if e > tolerance]
    modes = f"{n_used} of {n_available} modes"
    if not over:
        text = f"excited load sets within {tolerance:.2%} with {modes} ({listing or 'no load'})"
        return Check("truncation", "all", STATUS_OK, text, values)
    text = (
        f"the {modes} miss more than {tolerance:.2%} of the static response of the excited "
        f"load set(s) {', '.join(over)} ({listing}): the quasi-static deformation they cause "
        "(e.g. the centrifugal stretch) is not in the response; use more modes, "
        '[modes] static_correction for these sets, or fidelity = "auto"'
    )
    return Check("truncation", "all", STATUS_WARNING, text, values)


def _stored_truncation_errors(stored: Mapping[str, float], names: Sequence[str]):
    """The build record's truncation errors of ``names``; None when one is not stored.

    A NaN error (preprocess's word for a zero static response, a set with no load on the
    body: a beam's D_12 and D_22) is 0: the modes miss none of it."""
    if any(name not in stored for name in names):
        return None
    errors = np.array([stored[name] for name in names], dtype=float)
    return np.where(np.isfinite(errors), errors, 0.0)


# --------------------------------------------------------------------- hook
def quiet_divergence(function: Callable) -> Callable:
    """Run ``function`` with numpy's overflow and invalid-value warnings off.

    A diverging theory overflows to inf/NaN inside the integrator; that is
    reported by :func:`divergence_check` as a verdict, so numpy's
    ``RuntimeWarning`` lines would only repeat it without saying what it means.
    """

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with np.errstate(over="ignore", invalid="ignore"):
            return function(*args, **kwargs)

    return wrapper


def scene_campbell_checks(scene, motions: Mapping[str, object] | None = None) -> list[Check]:
    """The Campbell verdicts of a scene's theories, from the scene alone (before a run).

    Parameters
    ----------
    scene : flexbody.dynamics.scene.Scene
    motions : mapping of theory to motion, optional
        The motion of B each theory's run had (a free scene's; default: the scene's
        prescribed motion, or a free scene's rigid-body estimate).

    Returns
    -------
    list of Check
        One per theory in ``scene.theories`` (primary first).
    """
    unit = scene.model.units.time
    checks = []
    for theory in scene.theories:
        if motions is not None and theory in motions:
            motion = motions[theory]
        else:
            free = getattr(scene, "free", None)
            motion = scene.motion if free is None else free.estimate
        peak, axis = peak_spin(motion, scene.duration)
        checks.append(campbell_check(scene.model, axis, peak, theory, scene.primary_theory, unit))
    return checks


def assess_scene_run(scene, runs: Mapping[str, object], full_model=None) -> RunVerdicts:
    """All verdicts of a scene run.

    Parameters
    ----------
    scene : flexbody.dynamics.scene.Scene
    runs : mapping of str to flexbody.dynamics.results.TheoryRun
        Every theory run (``result.t``, ``result.q``).
    full_model : FlexibleBodyModel, optional
        The model file with all its modes, needed for the truncation error when
        the scene keeps fewer; read from ``scene.model_path`` when omitted.

    Returns
    -------
    RunVerdicts
    """
    from .pruning import active_load_sets

    model = scene.model
    primary = scene.primary_theory
    size, basis = body_size(model.nodes, model.phi, model.psi)
    motions = None
    if getattr(scene, "free", None) is not None:  # a free run: the motion each theory had
        from .free_scene import run_motion

        motions = {theory: run_motion(run.result) for theory, run in runs.items()}
    checks = [c for c in scene_campbell_checks(scene, motions) if c.theory in runs]
    for theory, theory_run in runs.items():
        result = theory_run.result
        deflection = max_nodal_deflection(model.phi, result.q)
        campbell = next((c for c in checks if c.name == "campbell" and c.theory == theory), None)
        divergence = divergence_check(
            result.t, deflection, size, theory, primary, campbell=campbell
        )
        checks.append(divergence)
        if divergence.status == STATUS_DIVERGED:
            text = "beyond the first-order range: the response diverged (see divergence)"
            checks.append(Check("deflection_range", theory, STATUS_WARNING, text, {}))
        else:
            checks.append(range_check(result.t, deflection, size, theory))
            checks.extend(
                point_checks(
                    scene,
                    theory,
                    theory_run.point_displacement,
                    theory_run.second_order_displacement,
                    _motion_of(scene, motions, theory),
                )
            )
    checks.extend(snap_checks(scene))
    excited = _motion_of(scene, motions, primary)
    checks.append(_truncation(scene, active_load_sets(excited, scene.duration), full_model))
    return RunVerdicts(primary, size, basis, tuple(checks))


def _motion_of(scene, motions, theory: str):
    """The motion of B that ``theory``'s run had: prescribed, or a free run's own."""
    return scene.motion if motions is None else motions.get(theory, scene.motion)


def snap_checks(scene) -> list[Check]:
    """``point_snap``: output points snapped far from where they were asked for, or onto
    the clamp (:mod:`flexbody.dynamics.point_snap`); none without output points."""
    if not scene.points:
        return []
    model = scene.model
    unit = model.units.length
    far = far_snapped_points(scene.points, model.nodes)
    stress_nodes = [int(k) for g in model.stress for k in np.asarray(g.nodes).reshape(-1)]
    clamp = clamped_points(scene.points, model.phi, model.psi, stress_nodes)
    values = {**far.values(), "clamped_points": np.array(clamp.warned, dtype=object)}
    parts = ([clamp.message(unit)] if clamp.names else []) + (
        [far.message(unit)] if far.names else []
    )
    if not parts:
        parts = [far.message(unit)]
    status = STATUS_WARNING if far.names or clamp.warned else STATUS_OK
    return [Check("point_snap", "all", status, "; ".join(parts), values)]


def point_checks(scene, theory: str, displacement, second, motion, *, spin=None) -> list[Check]:
    """The range at each output point against the arm that bends there
    (:mod:`flexbody.dynamics.point_range`) and, for the present theory, the growth of the
    centrifugal prestress by spin softening (:mod:`flexbody.dynamics.stiffening_limit`).

    ``displacement`` (nt, p, 3) is the points' total displacement (the second-order part
    ``second`` included where it is not None); ``motion`` the motion of B the run had, and
    ``spin`` its :func:`peak_spin` ``(rate, axis)`` where the caller has it already."""
    model = scene.model
    out = []
    if scene.points:
        nodes = np.array([p.node_index for p in scene.points], dtype=int)
        ranges = point_ranges(
            [p.name for p in scene.points],
            nodes,
            model.nodes,
            model.phi,
            model.psi,
            displacement - (0.0 if second is None else second),
            second,
            _has_second_order(model, nodes) & (second is not None),
            RANGE_FRACTION,
        )
        status = STATUS_WARNING if ranges.exceeded else STATUS_OK
        message = ranges.message(model.units.length)
        out.append(Check("point_range", theory, status, message, ranges.values()))
    peak, axis = peak_spin(motion, scene.duration) if spin is None else spin
    if theory == THEORY_PRESENT and peak > 0:
        growth = prestress_growth(model, axis, peak)
        ok = np.isfinite(growth.growth) and growth.growth <= scene.tolerance
        message = growth.message(scene.tolerance, f"rad/{model.units.time}")
        status = STATUS_UNCHECKED if not growth.judged else STATUS_OK if ok else STATUS_WARNING
        out.append(Check("stiffening_limit", theory, status, message, growth.values()))
    return out


def _has_second_order(model: FlexibleBodyModel, nodes: np.ndarray) -> np.ndarray:
    return second_order_rows(model, nodes) >= 0


def _truncation(scene, active: np.ndarray, full_model) -> Check:
    model = scene.model
    excited = [k for k in np.flatnonzero(active[:12]) if model.load_sets_computed[k]]
    names = [LOAD_SET_NAMES[k] for k in excited]
    stored = _stored_truncation_errors(model.build.truncation_errors, names)
    if stored is None:
        missing = [n for n in names if n not in model.build.truncation_errors]
        text = (
            f"the model's build record holds no truncation error of the excited load set(s) "
            f"{', '.join(missing)} (a model not built by `flexbody build`, or one whose "
            "record lost them): not checked; fix: rebuild the model with `flexbody build`"
        )
        return Check("truncation", "all", STATUS_UNCHECKED, text, {"load_sets": np.array(names)})
    n_used, n_all = scene.n_modes, scene.n_modes_available
    if n_used < n_all:
        if full_model is None:
            from flexbody.core.model import read_model

            full_model = read_model(scene.model_path)
        errors = scene_truncation_errors(
            full_model.omega, full_model.modal_forcing[:, excited], stored, n_used
        )
    else:
        errors = stored
    return truncation_check(names, errors, scene.tolerance, n_used, n_all)


# ------------------------------------------------------------------- output
def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in np.asarray(v).reshape(-1)) + ")"


def format_verdicts(verdicts: RunVerdicts, length_unit: str = "") -> list[str]:
    """Lines of the run summary: the overall verdict, then one line per check."""
    unit = f" {length_unit}" if length_unit else ""
    lines = [
        f"validity: {verdicts.overall} (body size L = {verdicts.body_size:.4g}{unit}, "
        f"{verdicts.body_size_basis}; docs/validity.md)"
    ]
    for c in verdicts.checks:
        flag = "" if c.status == STATUS_OK else f"{c.status.upper()}: "
        lines.append(f"  {c.name} [{c.theory}]: {flag}{c.message}")
    return lines


def _h5_name(check: Check) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", f"{check.name}_{check.theory}")


def write_verdicts(group, verdicts: RunVerdicts) -> None:
    """Store the verdicts in an (empty) HDF5 group, ``/verdicts`` of ``results.h5``.

    Layout (``docs/validity.md``): group attributes ``overall``,
    ``primary_theory``, ``primary_diverged``, ``body_size``, ``body_size_basis``,
    ``divergence_multiple``, ``range_fraction``; one subgroup per check named
    ``<check>_<theory>`` with attributes ``name``, ``theory``, ``status``,
    ``message`` and its values (arrays of names as strings).
    """
    import h5py

    group.attrs["overall"] = verdicts.overall
    group.attrs["primary_theory"] = verdicts.primary_theory
    group.attrs["primary_diverged"] = verdicts.primary_diverged
    group.attrs["body_size"] = verdicts.body_size
    group.attrs["body_size_basis"] = verdicts.body_size_basis
    group.attrs["divergence_multiple"] = DIVERGENCE_MULTIPLE
    group.attrs["range_fraction"] = RANGE_FRACTION
    for check in verdicts.checks:
        sub = group.create_group(_h5_name(check))
        for key in ("name", "theory", "status", "message"):
            sub.attrs[key] = getattr(check, key)
        for key, value in check.values.items():
            arr = np.asarray(value)
            if arr.dtype.kind in "biuf":
                sub.attrs[key] = arr
            else:
                sub.attrs[key] = np.array(
                    [str(v) for v in arr.reshape(-1)], dtype=h5py.string_dtype()
                )


def primary_divergence_message(verdicts: RunVerdicts) -> str | None:
    """The error line for a run whose primary theory diverged, else None."""
    for c in verdicts.checks:
        if (
            c.name == "divergence"
            and c.theory == verdicts.primary_theory
            and c.status == STATUS_DIVERGED
        ):
            return f"the primary ({c.theory}) theory diverged: {c.message}"
    return None
