"""The time-step rule: the step a fixed-step run takes, and the largest one it accepts.

One rule, three uses: the step of a run that gives none (a scene without
``[integrator] dt``, ``simulate_*`` without ``dt``), the step ``fidelity = "auto"``
chooses for its tolerance, and the check of a given ``dt`` / ``--dt``
(:func:`choose_time_step`, :func:`time_step_limit`).

**Why the period.**  Generalized-α and the implicit midpoint rule are
unconditionally stable, so a step that is too large never blows up — it quietly
returns a wrong answer.  On ``ẍ + ω²x = 0`` the one-step map of (x, v, a) has a
complex pair of eigenvalues ``|λ| e^{±iθ}``; the numerical frequency is θ/h and the
relative period error ``ωh/θ − 1`` (:func:`period_error`, exact).  For the
trapezoidal rule (ρ∞ = 1, and the implicit midpoint rule, which is the same map on
a linear system) ``θ = 2 arctan(ωh/2)``, so the error is ``(ωh)²/12 + O((ωh)⁴)``; the
dissipative ρ∞ < 1 add less than 15 % to it for ρ∞ ≥ 0.8.  With N steps per
period, ``ωh = 2π/N``:

    N = 10:  3.21 % per period (ρ∞ = 1), 3.25 % (0.9), 4.67 % (0.5),
    N = 20:  0.82 % (ρ∞ = 1), 0.83 % (0.9),     N = 30:  0.36 % (ρ∞ = 1), 0.37 % (0.9),
    and (ωh)²/12 ≤ tol  ⇔  N ≥ 2π/√(12·tol).

**What must be resolved** — the fastest of:

- the fastest kept *vibration* mode: the response oscillates at the modal
  frequencies.  Static-correction vectors (the model's ``static_correction_modes``)
  respond quasi-statically: their "frequency" is only the stiffness of a static
  shape, and the unconditionally stable schemes need not follow it;
- the largest spin rate |ω| of B over the run (:func:`peak_spin_rate`): gyroscopic
  coupling ``2 ω·g q̇`` moves the modal frequencies by up to |ω| and the
  centrifugal stiffening of a spinning beam raises its flapwise frequency above Ω;
- for a spin-up (Eq. 1) its rise time T: ω̇ = (Ω/T)(1 − cos 2πt/T) has period T; for a
  free scene each load pulse's rise time T (``amplitude · (1 − cos 2πt/T)``), which a
  free scene's estimate of B's motion lists as its ``time_scales``
  (:class:`flexbody.dynamics.free_scene.EstimatedMotion`: the body taken rigid, under
  the scene's holds and loads).

**The rule.**  ``dt = min_c P_c / N_c`` over these candidates c (period ``P_c``):

* *resolution limit* (:func:`time_step_limit`): ``N_c = 10`` for every candidate
  (:data:`MIN_STEPS_PER_PERIOD`, 3.2 % per period) — a given ``dt`` above it is
  refused unless forced; every chosen step lies within it.
* *with a tolerance* (``fidelity = "auto"``): the response to ``tol`` —
  ``N = max(20, ⌈2π/√(12·tol)⌉)`` steps per period of the fastest kept vibration
  mode (:func:`steps_per_period`; never fewer than 20, as the phase error
  accumulates over the periods of a run: 20 kept the accuracy benchmark's runs
  within 1–2 %), and the frame's motion (spin, rise) at the resolution limit.
  Not estimated: how far a fast spin moves the modal frequencies (centrifugal
  stiffening, gyroscopic splitting) — where the peak spin is comparable to the fastest
  kept mode the response may oscillate up to ~1.1 Ω, so a tighter tolerance or a
  given ``dt`` is the safe choice there.
* *without one* (the engine's default): everything the engine knows of at
  :data:`DEFAULT_STEPS_PER_PERIOD` = 30 steps per period (0.37 %) — every kept mode,
  static-correction vectors included, the spin and the rise — and at least
  :data:`DEFAULT_STEPS_PER_RUN` = 300 steps over the run (the history is stored at
  the steps).  Without a stated accuracy it does not pick what matters.

The adaptive scipy methods choose their own steps: no limit applies, and the rule's
default gives only the spacing of their output.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from flexbody.core.model import FlexibleBodyModel

from .integrators import SCIPY_METHODS, generalized_alpha_parameters
from .kinematics import frame_history, motion_sample_times
from .motion import SpinUp

__all__ = [
    "MIN_STEPS_PER_PERIOD",
    "MIN_STEPS_FOR_TOLERANCE",
    "DEFAULT_STEPS_PER_PERIOD",
    "DEFAULT_STEPS_PER_RUN",
    "FIXED_STEP_METHODS",
    "TimeStepChoice",
    "choose_time_step",
    "period_error",
    "peak_spin_rate",
    "steps_per_period",
    "time_step_limit",
    "vibration_modes",
    "run_samples",
    "run_memory_bytes",
    "memory_limit",
    "available_memory",
    "MEMORY_FRACTION",
]

#: Fewest steps per period of the fastest motion a fixed-step run must resolve.
MIN_STEPS_PER_PERIOD = 10
#: Fewest steps per period of the fastest kept vibration mode for a stated tolerance.
MIN_STEPS_FOR_TOLERANCE = 20
#: Steps per period of every mode and motion without a stated tolerance.
DEFAULT_STEPS_PER_PERIOD = 30
#: Fewest steps over a run without a stated tolerance.
DEFAULT_STEPS_PER_RUN = 300
#: The schemes that step with ``dt`` (the others choose their own steps).
FIXED_STEP_METHODS = ("generalized-alpha", "implicit-midpoint")

_SCHEME_NAMES = {
    "generalized-alpha": "generalized-α",
    "implicit-midpoint": "the implicit midpoint rule",
}


@dataclass(frozen=True)
class TimeStepChoice:
    """A time step and why it is what it is.

    Attributes
    ----------
    dt : float
        The step [time] (for an adaptive method: the spacing of its output).
    reason : str
        In words: the rule and the motion that set it, e.g. ``"1/20 of the period
        0.05934 s of mode 1 (ω = 105.9 rad/s), the fastest kept vibration mode
        (...) → dt = 0.00297 s"``.
    """

    dt: float
    reason: str


def period_error(omega_dt: float, rho_inf: float = 0.9) -> float:
    """Relative period error T̄/T − 1 of generalized-α on ẍ + ω²x = 0 at step ω·dt.

    The one-step map of (x, v, a) — ``(1−α_m) a₁ + α_m a₀ + ω²((1−α_f) x₁ + α_f x₀) = 0``,
    ``x₁ = x₀ + h v₀ + h²((½−β) a₀ + β a₁)``, ``v₁ = v₀ + h((1−γ) a₀ + γ a₁)`` — has a
    complex pair of eigenvalues |λ| e^{±iθ}; the numerical frequency is θ/h, so the
    period error is ω h / θ − 1 (the module docstring and
    docs/scene-format.md#time-step-limit derive the trapezoidal case, ρ∞ = 1:
    θ = 2 arctan(ωh/2), error ≈ (ωh)²/12; it is also the implicit midpoint rule's).

    Parameters
    ----------
    omega_dt : float
        ω h > 0 [rad].
    rho_inf : float
        Spectral radius at infinite frequency, in [0, 1].
    """
    p = generalized_alpha_parameters(rho_inf)
    w2 = float(omega_dt) ** 2  # units with h = 1, ω = omega_dt
    # rows: the three relations with unknowns (x1, v1, a1) on the left, (x0, v0, a0) right
    lhs = np.array(
        [[w2 * (1 - p.alpha_f), 0.0, 1 - p.alpha_m], [1.0, 0.0, -p.beta], [0.0, 1.0, -p.gamma]]
    )
    rhs = np.array(
        [[-w2 * p.alpha_f, 0.0, -p.alpha_m], [1.0, 1.0, 0.5 - p.beta], [0.0, 1.0, 1 - p.gamma]]
    )
    eigenvalues = np.linalg.eigvals(np.linalg.solve(lhs, rhs))
    principal = eigenvalues[np.argmax(np.abs(eigenvalues.imag))]  # the oscillating pair
    theta = abs(float(np.angle(principal)))
    return float(omega_dt) / theta - 1.0


def vibration_modes(model: FlexibleBodyModel) -> np.ndarray:
    """0-based indices of the model's vibration modes (not static-correction vectors)."""
    return np.setdiff1d(np.arange(model.n_modes), model.static_correction_modes)


def peak_spin_rate(motion, duration: float, n_samples: int = 2001) -> float:
    """max |ω(t)| of B over [0, duration] (a table's own sample times included) [rad/time]."""
    times = motion_sample_times(motion, duration, n_samples)
    rates = np.asarray(frame_history(motion, times).angular_velocity, dtype=float)
    return float(np.max(np.linalg.norm(rates, axis=1)))


def steps_per_period(tolerance: float | None) -> int:
    """Steps per period of the fastest kept vibration mode for a relative accuracy ``tolerance``.

    The relative period error is ≈ (ω dt)²/12; keeping it at most the tolerance
    gives ω dt ≤ √(12 tol), i.e. N ≥ 2π / √(12 tol) steps per period — and never
    fewer than :data:`MIN_STEPS_FOR_TOLERANCE`, since the phase error accumulates
    over the periods of a run.  None (no tolerance stated):
    :data:`DEFAULT_STEPS_PER_PERIOD`.

    Parameters
    ----------
    tolerance : float or None
        Target relative accuracy, > 0.
    """
    if tolerance is None:
        return DEFAULT_STEPS_PER_PERIOD
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be positive and finite, got {tolerance!r}")
    return max(MIN_STEPS_FOR_TOLERANCE, math.ceil(2 * math.pi / math.sqrt(12.0 * tolerance)))


# ------------------------------------------------------------------- the candidates
def _mode_candidate(
    model: FlexibleBodyModel, modes: np.ndarray, vibration: bool
) -> tuple[float, str] | None:
    """(ω, words) of the fastest of ``modes``, or None."""
    if not modes.size:
        return None
    k = int(modes[np.argmax(model.omega[modes])])
    w = float(model.omega[k])
    if w <= 0:
        return None
    unit = model.units.time
    if vibration or k not in set(model.static_correction_modes.tolist()):
        return w, f"mode {k + 1} (ω = {w:.4g} rad/{unit})"
    return w, f"mode {k + 1} (a static-correction vector, ω = {w:.4g} rad/{unit})"


def _motion_candidates(model: FlexibleBodyModel, motion, duration: float) -> list:
    """(ω, words) of the frame's motion: the peak spin rate and a spin-up's rise."""
    out = []
    rate = peak_spin_rate(motion, duration)
    if rate > 0:
        out.append((rate, f"the peak spin rate |ω| = {rate:.4g} rad/{model.units.time}"))
    if isinstance(motion, SpinUp) and motion.final_rate != 0:
        out.append(
            (2 * math.pi / motion.rise_time, f"the spin-up's rise time T = {motion.rise_time:g}")
        )
    # a free scene's estimate of B's motion names its loads' time scales (pulse rise times)
    for period, what in getattr(motion, "time_scales", ()):
        out.append((2 * math.pi / period, what))
    return out


def _check_method(method: str) -> None:
    if method not in FIXED_STEP_METHODS and method not in SCIPY_METHODS:
        raise ValueError(
            f"unknown method {method!r}; choose one of {[*FIXED_STEP_METHODS, *SCIPY_METHODS]}"
        )


def time_step_limit(
    model: FlexibleBodyModel,
    motion,
    duration: float,
    method: str = "generalized-alpha",
    rho_inf: float = 0.9,
) -> tuple[float | None, str]:
    """Largest fixed step that resolves ``model`` under ``motion``, and what sets it.

    :data:`MIN_STEPS_PER_PERIOD` steps per period of the fastest kept vibration
    mode, the peak spin rate or the spin-up's rise time, whichever is shortest.

    Parameters
    ----------
    model : FlexibleBodyModel
        The model as simulated (truncated to the scene's modes).
    motion : object with ``state(t)``
        Motion of B (``SpinUp``, ``ConstantRates``, ``TabulatedMotion``, …).
    duration : float
        Run duration [time].
    method : str
        Integrator; only ``"generalized-alpha"`` and ``"implicit-midpoint"`` step
        with ``dt``.
    rho_inf : float
        Generalized-α's spectral radius at infinity (for the period error quoted
        in ``why``; the implicit midpoint rule's is that of ρ∞ = 1).

    Returns
    -------
    (dt_max, why) : (float or None, str)
        ``None`` when no limit applies (adaptive methods, nothing moves).
    """
    _check_method(method)
    if method not in FIXED_STEP_METHODS:
        return None, "an adaptive method (it chooses its own steps)"
    candidates = _motion_candidates(model, motion, duration)
    fastest_mode = _mode_candidate(model, vibration_modes(model), vibration=True)
    if fastest_mode is not None:
        candidates.insert(0, fastest_mode)
    if not candidates:
        return None, "nothing that moves"
    fastest, what = max(candidates)
    period = 2 * math.pi / fastest
    limit = period / MIN_STEPS_PER_PERIOD
    rho = rho_inf if method == "generalized-alpha" else 1.0
    error = period_error(2 * math.pi / MIN_STEPS_PER_PERIOD, rho)
    where = f"ρ∞ = {rho_inf:g}" if method == "generalized-alpha" else "as ρ∞ = 1"
    return limit, (
        f"{_SCHEME_NAMES[method]} for {what}: {MIN_STEPS_PER_PERIOD} steps per period "
        f"{period:.4g}, where its period error is {error:.1%} ({where})"
    )


def choose_time_step(
    model: FlexibleBodyModel,
    motion,
    duration: float,
    *,
    method: str = "generalized-alpha",
    tolerance: float | None = None,
    rho_inf: float = 0.9,
    output_interval: float | None = None,
) -> TimeStepChoice:
    """The time step of a run that gives none, and why (the rule of the module docstring).

    Parameters
    ----------
    model : FlexibleBodyModel
        The model as simulated.
    motion : object with ``state(t)``
        Motion of B over the run (free motion: its initial rates held,
        ``ConstantRates``).
    duration : float
        Run duration [time], > 0.
    method : str
        ``"generalized-alpha"``, ``"implicit-midpoint"`` or a scipy method (then
        the result spaces the output only).
    tolerance : float or None
        Target relative accuracy (``fidelity = "auto"``); None: the engine's default.
    rho_inf : float
        Generalized-α's spectral radius at infinity (for the error quoted).
    output_interval : float or None
        The run's output spacing Δ: a fixed step is lowered to ``Δ / ceil(Δ / dt)`` when
        the duration is a whole number of Δ, so that the stored samples (every
        round(Δ/h)-th step of ``h = duration / ceil(duration / dt)``) lie exactly Δ apart
        (a smaller step only resolves more).

    Returns
    -------
    TimeStepChoice
        Always within :func:`time_step_limit`.
    """
    _check_method(method)
    duration = float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be positive and finite, got {duration!r}")
    unit = model.units.time
    steps = steps_per_period(tolerance)
    # (step, words) of each candidate: P_c / N_c
    options: list[tuple[float, str]] = []
    if tolerance is None:
        mode = _mode_candidate(model, np.arange(model.n_modes), vibration=False)
        for w, what in ([mode] if mode else []) + _motion_candidates(model, motion, duration):
            options.append((2.0 * math.pi / w / steps, _period_words(steps, w, what, unit)))
        options.append(
            (
                duration / DEFAULT_STEPS_PER_RUN,
                f"duration/{DEFAULT_STEPS_PER_RUN} = {duration:g}/{DEFAULT_STEPS_PER_RUN} {unit}",
            )
        )
        rule = (
            f"the engine's default: {steps} steps per period of every kept mode and of the "
            f"frame's motion, at least {DEFAULT_STEPS_PER_RUN} steps over the run"
        )
    else:
        mode = _mode_candidate(model, vibration_modes(model), vibration=True)
        if mode is not None:
            w, what = mode
            options.append(
                (
                    2.0 * math.pi / w / steps,
                    _period_words(steps, w, f"{what}, the fastest kept vibration mode", unit),
                )
            )
        for w, what in _motion_candidates(model, motion, duration):
            floor = MIN_STEPS_PER_PERIOD
            options.append(
                (
                    2.0 * math.pi / w / floor,
                    _period_words(floor, w, what, unit) + " (resolution limit)",
                )
            )
        if not options:
            options.append((duration, "the duration (nothing moves)"))
        rule = (
            f"{steps} = max({MIN_STEPS_FOR_TOLERANCE}, 2π/√(12·tol)) steps per vibration period "
            f"for tolerance {tolerance:g}: period error (ω dt)²/12 ≤ tolerance"
        )
    dt, what = min(options)
    if method in FIXED_STEP_METHODS:
        rho = rho_inf if method == "generalized-alpha" else 1.0
        error = period_error(2.0 * math.pi / steps, rho)
        scheme = f"{_SCHEME_NAMES[method]}'s period error at {steps} steps {error:.2%}"
        reason = f"{what} ({rule}; {scheme}) → dt = {dt:.4g} {unit}"
        fitted = _fit_output_interval(dt, output_interval, duration)
        if fitted != dt:
            per_sample = round(output_interval / fitted)
            reason += (
                f"; lowered to {fitted:.4g} so that output_interval {output_interval:g} is "
                f"{per_sample} step{'s' if per_sample > 1 else ''}"
            )
            dt = fitted
    else:
        reason = (
            f"output spacing only ({method} chooses its own steps): {what} ({rule}) → "
            f"{dt:.4g} {unit}"
        )
    return TimeStepChoice(dt=float(dt), reason=reason)


def _fit_output_interval(dt: float, interval: float | None, duration: float) -> float:
    """``dt`` lowered to a whole fraction of ``interval`` where ``duration`` is a whole
    number of it (else ``dt``): see :func:`choose_time_step`."""
    if interval is None:
        return dt
    samples = duration / interval
    if round(samples) < 1 or abs(samples - round(samples)) > 1e-9 * samples:
        return dt
    return interval / math.ceil(interval / dt - 1e-9)


def _period_words(steps: int, omega: float, what: str, unit: str) -> str:
    return f"1/{steps} of the period {2 * math.pi / omega:.4g} {unit} of {what}"


# ------------------------------------------------------------------- the run's size
#: Bytes a prescribed run holds per step whether or not it is stored (its time grid,
#: step sizes, balance times, the kept-sample map: the peak resident memory grew by
#: 31 B a step on the 8-mode spin-up beam and 40 B on a 1-mode body, output sparse).
_PRESCRIBED_STEP_BYTES = 64
#: A free run keeps every step's state before it samples the output: 8 B × (4ν + 40)
#: (measured 500 B at 8 modes).
_FREE_STEP_BYTES = (32, 320)
#: Bytes per stored sample and theory: ``base + per_mode·ν + per_point·points`` (the
#: states, energies, hub loads, frame history, point displacements and the results'
#: columns and files; the peak resident memory grew by 1340 B a sample on the 8-mode
#: spin-up beam with one point, every step stored, and a free run's by 3000 B: the
#: constants are about 1.3× those).
_PRESCRIBED_SAMPLE_BYTES = (1200, 32, 200)
_FREE_SAMPLE_BYTES = (2800, 128, 200)


def run_samples(
    duration: float, dt: float, output_interval: float | None, method: str
) -> tuple[int, int]:
    """Steps and stored samples of a run, as the drivers lay them out.

    Parameters
    ----------
    duration : float
        [time], > 0.
    dt : float
        The fixed step, or for an adaptive method the output spacing [time].
    output_interval : float or None
        Spacing of the stored output (None: every step).
    method : str
        The integrator.

    Returns
    -------
    (n_steps, n_samples) : (int, int)
        ``n_steps`` is 0 for an adaptive method (it chooses its own steps; only its
        output is laid out in advance).
    """
    ratio = float(duration) / float(dt)
    if method not in FIXED_STEP_METHODS:
        spacing = output_interval if output_interval is not None else dt
        return 0, int(math.ceil(float(duration) / spacing - 1e-9)) + 1
    n_steps = max(1, math.ceil(ratio - 1e-9))
    if output_interval is None:
        return n_steps, n_steps + 1
    stride = max(1, round(output_interval / (duration / n_steps)))
    return n_steps, n_steps // stride + 1 + (1 if n_steps % stride else 0)


def run_memory_bytes(
    n_steps: int,
    n_samples: int,
    n_modes: int,
    *,
    n_points: int = 0,
    n_theories: int = 1,
    free: bool = False,
) -> float:
    """Estimated memory of a run's step arrays and stored outputs [bytes].

    A measured model (the constants above, about 1.3–2× the growth of the peak
    resident memory measured on the 8-mode spin-up beam): the arrays a run holds per step,
    and per stored sample and theory its states, energies, hub loads, frame
    history and point columns.  The batched matrices of the fast path are built in
    chunks of a few MB (:mod:`flexbody.dynamics.integrators`) and do not grow with
    the run.

    Parameters
    ----------
    n_steps, n_samples : int
        From :func:`run_samples`.
    n_modes : int
        ν.
    n_points : int
        Output points.
    n_theories : int
        Runs held together (``compare = true``: 2).
    free : bool
        A free run (B's state an unknown: more per step and per sample).
    """
    if free:
        per_step = _FREE_STEP_BYTES[0] * n_modes + _FREE_STEP_BYTES[1]
        base, per_mode, per_point = _FREE_SAMPLE_BYTES
    else:
        per_step = _PRESCRIBED_STEP_BYTES
        base, per_mode, per_point = _PRESCRIBED_SAMPLE_BYTES
    per_sample = base + per_mode * n_modes + per_point * n_points
    return float(n_steps) * per_step + float(n_samples) * n_theories * per_sample


#: A run may plan to hold at most this fraction of the memory available now: the
#: rule of ``flexbody sweep`` too (:data:`flexbody.dynamics.sweep.MEMORY_FRACTION` is
#: this number; the sweep reads the memory with :func:`available_memory`).
MEMORY_FRACTION = 0.5


def available_memory() -> int:
    """Bytes of memory available now (``MemAvailable``), or a large number if unknown
    (a run's and a sweep's reading of it)."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 2**62


def memory_limit() -> tuple[float, float, float]:
    """The memory a run may plan to hold: :data:`MEMORY_FRACTION` of what is available.

    Returns
    -------
    (limit, available, fraction) : (float, float, float)
        ``fraction`` of the memory ``available`` now [bytes].
    """
    available = float(available_memory())
    return MEMORY_FRACTION * available, available, MEMORY_FRACTION
