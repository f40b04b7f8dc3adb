"""Prescribed motion of the reference frame B (docs/design.md §2, paper Eq. 1).

A prescribed motion is any object with a ``state(t)`` method returning a
:class:`FrameState`: the B-components of the velocity of O, their time
derivative, the angular velocity of B in N and its derivative.  The built-in
profiles give analytic derivatives (no finite differences) and also a
vectorized ``states(times)`` returning a
:class:`~flexbody.dynamics.kinematics.FrameHistory` (the same numbers as ``state(t)``
at each time, for the batched fast path and the load-set check).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from flexbody.core.errors import SceneError

from .kinematics import FrameHistory

__all__ = [
    "FrameState",
    "PrescribedMotion",
    "SpinUp",
    "ConstantRates",
    "TabulatedMotion",
    "spin_up_rate",
    "INTERPOLATIONS",
    "OVERSHOOT_SHARE",
    "table_interpolant",
    "interpolant_extremes",
    "overshoot_warning",
    "warn_once",
]

#: The messages :func:`warn_once` has given in this process.
_SAID: set[str] = set()


def warn_once(message: str) -> None:
    """``warnings.warn(message)`` the first time this process meets ``message``.

    A scene file is read more than once in a run (validated first, then bound), and
    anything that changes the warning filters in between (an import, a
    ``catch_warnings`` block) resets Python's own once-per-location memory; the
    messages name their scene file, so one said is one scene's.
    """
    if message in _SAID:
        return
    _SAID.add(message)
    warnings.warn(message, stacklevel=3)


#: How a table is interpolated: ``"spline"`` (scipy's not-a-knot C² cubic spline, the
#: default) or ``"pchip"`` (scipy's PchipInterpolator: C¹, monotone between samples,
#: never leaves the range of two neighbouring samples).
INTERPOLATIONS: tuple[str, ...] = ("spline", "pchip")
#: A table's interpolant that leaves the range of a column's tabulated values by more
#: than this share of that range is warned about (:func:`overshoot_warning`): 1 % is
#: the engine's default accuracy tolerance (``tolerance = 0.01``), and the centrifugal
#: loads go as ω², so a spin 1 % above the table's already moves them by 2 %.
OVERSHOOT_SHARE = 0.01


@dataclass(frozen=True)
class FrameState:
    """Kinematic state of B at one instant, all in B components.

    Attributes
    ----------
    velocity : (3,)
        ``u1..3 = v^O · b_i`` [length/time].
    velocity_rate : (3,)
        ``u̇1..3`` (derivative of the B components) [length/time²].
    angular_velocity : (3,)
        ``u4..6 = ω · b_i`` [rad/time].
    angular_acceleration : (3,)
        ``u̇4..6`` [rad/time²] (equals the B components of α since ω̇ is the
        same in N and B).
    """

    velocity: np.ndarray
    velocity_rate: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray

    @property
    def origin_acceleration(self) -> np.ndarray:
        """``a0 = u̇ + ω × v``: acceleration of O in N, B components (3,)."""
        w, v = self.angular_velocity, self.velocity
        # written out: np.cross costs ~70 µs per call on 3-vectors, this ~2 µs
        return self.velocity_rate + np.array(
            [w[1] * v[2] - w[2] * v[1], w[2] * v[0] - w[0] * v[2], w[0] * v[1] - w[1] * v[0]]
        )


class PrescribedMotion(Protocol):
    """Anything with ``state(t) -> FrameState``."""

    def state(self, t: float) -> FrameState: ...


def _unit(axis, what: str) -> np.ndarray:
    a = np.asarray(axis, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise SceneError(f"{what}: axis must be 3 finite numbers, got {axis!r}")
    n = np.linalg.norm(a)
    if n == 0:
        raise SceneError(f"{what}: axis must be non-zero")
    return a / n


def spin_up_rate(t: float, final_rate: float, rise_time: float) -> tuple[float, float]:
    """Paper Eq. 1: spin rate and its derivative at time ``t``.

    ``ω(t) = (Ω/T)(t − (T/2π) sin(2πt/T))`` for ``t < T``, ``Ω`` after;
    ``ω̇(t) = (Ω/T)(1 − cos(2πt/T))`` for ``t < T``, 0 after.

    Returns
    -------
    (rate, rate_derivative) : tuple of float  [rad/time, rad/time²]
    """
    if t <= 0.0:
        return 0.0, 0.0
    if t >= rise_time:
        return float(final_rate), 0.0
    s = 2.0 * np.pi * t / rise_time
    rate = final_rate / rise_time * (t - rise_time / (2.0 * np.pi) * np.sin(s))
    return float(rate), float(final_rate / rise_time * (1.0 - np.cos(s)))


@dataclass(frozen=True)
class SpinUp:
    """Spin-up by Eq. 1 about a fixed axis of B, O fixed in N.

    Parameters
    ----------
    axis : (3,)
        Spin axis in B (normalized internally).
    final_rate : float
        Steady spin Ω [rad/time].
    rise_time : float
        Spin-up time T [time], > 0.
    """

    axis: np.ndarray
    final_rate: float
    rise_time: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "axis", _unit(self.axis, "spin-up"))
        if not np.isfinite(self.final_rate):
            raise SceneError(f"spin-up: final rate must be finite, got {self.final_rate!r}")
        if not (np.isfinite(self.rise_time) and self.rise_time > 0):
            raise SceneError(f"spin-up: rise time T must be > 0, got {self.rise_time!r}")

    def state(self, t: float) -> FrameState:
        rate, rate_dot = spin_up_rate(t, self.final_rate, self.rise_time)
        zero = np.zeros(3)
        return FrameState(zero, zero.copy(), rate * self.axis, rate_dot * self.axis)

    def states(self, times) -> FrameHistory:
        """Eq. 1 at all ``times`` (n,) at once."""
        t = np.asarray(times, dtype=float).reshape(-1)
        big_t, big_omega = float(self.rise_time), float(self.final_rate)
        inside = (t > 0.0) & (t < big_t)
        s = 2.0 * np.pi * t / big_t
        rate = np.where(inside, big_omega / big_t * (t - big_t / (2.0 * np.pi) * np.sin(s)), 0.0)
        rate = np.where(t >= big_t, big_omega, rate)
        rate_dot = np.where(inside, big_omega / big_t * (1.0 - np.cos(s)), 0.0)
        zero = np.zeros((t.shape[0], 3))
        return FrameHistory(
            zero, zero.copy(), rate[:, None] * self.axis, rate_dot[:, None] * self.axis
        )


@dataclass(frozen=True)
class ConstantRates:
    """Constant B components of v^O and ω (e.g. steady spin)."""

    velocity: np.ndarray
    angular_velocity: np.ndarray

    def __post_init__(self) -> None:
        for name in ("velocity", "angular_velocity"):
            v = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise SceneError(f"constant motion: {name} must be 3 finite numbers")
            object.__setattr__(self, name, v)

    def state(self, t: float) -> FrameState:
        zero = np.zeros(3)
        return FrameState(self.velocity, zero, self.angular_velocity, zero.copy())

    def states(self, times) -> FrameHistory:
        """The constant rates at all ``times`` (n,)."""
        n = np.asarray(times, dtype=float).reshape(-1).shape[0]
        zero = np.zeros((n, 3))
        v = np.broadcast_to(self.velocity, (n, 3)).copy()
        w = np.broadcast_to(self.angular_velocity, (n, 3)).copy()
        return FrameHistory(v, zero, w, zero.copy())


@dataclass(frozen=True)
class TabulatedMotion:
    """General 6-DOF motion from a table of v(t), ω(t) in B components.

    Interpolated by a C² cubic spline (scipy's not-a-knot ``CubicSpline``) or, with
    ``interpolation = "pchip"``, by scipy's ``PchipInterpolator`` (C¹, no overshoot);
    derivatives are the interpolant's (exact for it). Outside the table the end values
    are held with zero rates.  A spline may swing beyond the tabulated values near a
    corner of the table (:func:`interpolant_extremes`; the scene readers warn,
    :func:`overshoot_warning`).

    Parameters
    ----------
    time : (m,)
        Strictly increasing sample times, m ≥ 2.
    velocity : (m, 3)
        ``u1..3`` samples.
    angular_velocity : (m, 3)
        ``u4..6`` samples.
    interpolation : str
        One of :data:`INTERPOLATIONS` (default ``"spline"``).
    """

    time: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    interpolation: str = "spline"

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float).reshape(-1)
        if t.size < 2:
            raise SceneError("motion table: needs at least 2 rows")
        if not np.all(np.isfinite(t)):
            raise SceneError("motion table: column 't' contains NaN or Inf")
        bad = np.nonzero(np.diff(t) <= 0)[0]
        if bad.size:
            i = int(bad[0])
            raise SceneError(
                f"motion table: time must increase strictly, but row {i + 2} has "
                f"t = {t[i + 1]!r} after t = {t[i]!r} (sort the table or remove duplicates)"
            )
        for name in ("velocity", "angular_velocity"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (t.size, 3):
                raise SceneError(f"motion table: {name} must have shape ({t.size}, 3)")
            if not np.all(np.isfinite(v)):
                raise SceneError(f"motion table: {name} contains NaN or Inf")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "_v", table_interpolant(t, self.velocity, self.interpolation))
        object.__setattr__(
            self, "_w", table_interpolant(t, self.angular_velocity, self.interpolation)
        )

    @property
    def coefficients(self) -> np.ndarray:
        """The interpolant's piecewise-cubic coefficients of ``v1..v3, w1..w3``,
        (4, m − 1, 6) (scipy ``PPoly.c``, highest power first)."""
        return np.concatenate([self._v.c, self._w.c], axis=2)

    def state(self, t: float) -> FrameState:
        if t <= self.time[0] or t >= self.time[-1]:
            i = 0 if t <= self.time[0] else -1
            zero = np.zeros(3)
            return FrameState(self.velocity[i], zero, self.angular_velocity[i], zero.copy())
        v, w = self._v, self._w
        return FrameState(v(t), v(t, 1), w(t), w(t, 1))

    def states(self, times) -> FrameHistory:
        """Spline values and rates at all ``times`` (n,); end values held outside."""
        t = np.asarray(times, dtype=float).reshape(-1)
        inside = (t > self.time[0]) & (t < self.time[-1])
        tc = np.clip(t, self.time[0], self.time[-1])
        v, w = self._v(tc), self._w(tc)
        mask = inside[:, None]
        v_rate = np.where(mask, self._v(tc, 1), 0.0)
        w_rate = np.where(mask, self._w(tc, 1), 0.0)
        before = t <= self.time[0]
        after = t >= self.time[-1]
        v[before], w[before] = self.velocity[0], self.angular_velocity[0]
        v[after], w[after] = self.velocity[-1], self.angular_velocity[-1]
        return FrameHistory(v, v_rate, w, w_rate)


def table_interpolant(time: np.ndarray, values: np.ndarray, interpolation: str = "spline"):
    """The interpolant of a table's columns over ``time``: a scipy ``PPoly``.

    Parameters
    ----------
    time : (m,)
        Strictly increasing sample times.
    values : (m, k)
        The columns.
    interpolation : str
        ``"spline"``: ``scipy.interpolate.CubicSpline`` (not-a-knot, C²);
        ``"pchip"``: ``scipy.interpolate.PchipInterpolator`` (C¹, monotone).

    Returns
    -------
    scipy.interpolate.PPoly
        Callable ``f(t, nu=0)`` (values and derivatives), with coefficients ``c``
        (4, m − 1, k) and breakpoints ``x``.
    """
    from scipy.interpolate import CubicSpline, PchipInterpolator  # ~0.15 s: only for tables

    if interpolation == "spline":
        return CubicSpline(time, values, axis=0)
    if interpolation == "pchip":
        return PchipInterpolator(time, values, axis=0)
    raise SceneError(
        f"interpolation {interpolation!r} is not one of "
        + ", ".join(repr(i) for i in INTERPOLATIONS)
    )


def interpolant_extremes(
    time: np.ndarray, coefficients: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact minimum and maximum of a piecewise cubic over its breakpoints, per column.

    On each interval ``[t_i, t_{i+1}]`` the cubic ``c0 s³ + c1 s² + c2 s + c3``
    (``s = t − t_i``) is extreme at an end or where its derivative
    ``3 c0 s² + 2 c1 s + c2`` vanishes inside; all these candidates are evaluated.

    Parameters
    ----------
    time : (m,)
        Breakpoints.
    coefficients : (4, m − 1, k)
        The ``PPoly`` coefficients, highest power first.

    Returns
    -------
    low, t_low, high, t_high : (k,) each
        The minimum and maximum of each column and the times they are reached.
    """
    t = np.asarray(time, dtype=float)
    c = np.asarray(coefficients, dtype=float)
    h = np.diff(t)[:, None]  # (m − 1, 1)
    a, b, d = 3.0 * c[0], 2.0 * c[1], c[2]
    disc = b * b - 4.0 * a * d
    root = np.sqrt(np.where(disc > 0.0, disc, 0.0))
    scale = np.maximum(np.abs(b), np.abs(d) * h) + np.abs(a) * h * h
    quadratic = np.abs(a) * h * h > 1e-12 * scale
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = np.where(quadratic, (-b + root) / (2.0 * a), -d / b)
        s2 = np.where(quadratic, (-b - root) / (2.0 * a), -d / b)
    candidates = [np.zeros_like(d), np.broadcast_to(h, d.shape)]
    for s in (s1, s2):
        inside = np.isfinite(s) & (s > 0.0) & (s < h) & ((disc >= 0.0) | ~quadratic)
        candidates.append(np.where(inside, s, 0.0))
    s_all = np.stack(candidates)  # (4, m − 1, k)
    value = ((c[0] * s_all + c[1]) * s_all + c[2]) * s_all + c[3]
    flat = value.reshape(-1, value.shape[-1])
    times = (t[:-1][None, :, None] + s_all).reshape(flat.shape)
    lo, hi = np.argmin(flat, axis=0), np.argmax(flat, axis=0)
    cols = np.arange(flat.shape[1])
    return flat[lo, cols], times[lo, cols], flat[hi, cols], times[hi, cols]


def _worst(time: np.ndarray, values: np.ndarray, coefficients: np.ndarray):
    """(column, time, value) of the largest overshoot above :data:`OVERSHOOT_SHARE`."""
    low, t_low, high, t_high = interpolant_extremes(time, coefficients)
    top, bottom = values.max(axis=0), values.min(axis=0)
    span = top - bottom
    excess = np.maximum(high - top, bottom - low)
    share = np.where(span > 0.0, excess / np.where(span > 0.0, span, 1.0), 0.0)
    j = int(np.argmax(share))
    if share[j] <= OVERSHOOT_SHARE:
        return None
    if high[j] - top[j] >= bottom[j] - low[j]:
        return j, float(t_high[j]), float(high[j])
    return j, float(t_low[j]), float(low[j])


def overshoot_warning(
    what: str,
    time: np.ndarray,
    values: np.ndarray,
    coefficients: np.ndarray,
    columns: tuple[str, ...],
    fix: str,
) -> None:
    """Warn (once per table) when its interpolant leaves a column's tabulated range.

    The warning names the table (``what``), the column, the time and the value the
    interpolant reaches, the tabulated range and ``fix``.  Nothing when every column
    stays within :data:`OVERSHOOT_SHARE` of its range (a constant column cannot
    overshoot: its interpolant is that constant).

    Parameters
    ----------
    what : str
        E.g. ``"scene file S: motion table F"``.
    time : (m,), values : (m, k)
        The table.
    coefficients : (4, m − 1, k)
        Its interpolant's coefficients (``c`` of :func:`table_interpolant`).
    columns : tuple of str
        The k column names.
    fix : str
        What to do about it.
    """
    values = np.asarray(values, dtype=float).reshape(len(time), -1)
    worst = _worst(time, values, coefficients)
    if worst is None:
        return
    j, t, value = worst
    lo, hi = float(values[:, j].min()), float(values[:, j].max())
    share = max(value - hi, lo - value) / (hi - lo)
    warn_once(
        f"{what}: the interpolation through column {columns[j]} reaches {value:.6g} at "
        f"t = {t:.6g}, outside the tabulated range [{lo:.6g}, {hi:.6g}] by {share:.1%} of "
        f"it (more than {OVERSHOOT_SHARE:.0%}): what is run is not what is tabulated "
        f"there; fix: {fix}"
    )
