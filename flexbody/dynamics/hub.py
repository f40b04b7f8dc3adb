"""The rigid hub of a free scene and the loads applied to it (``[hub]``, ``[[loads]]``).

A free-flying body usually carries a rigid part — a spacecraft bus, a rotor hub —
that the finite-element model does not hold.  It is rigid and attached to B (it
moves with the clamp), so it adds to the body's rigid invariants only (docs/design.md
§4): with hub mass ``m_h``, centre ``r_h`` (B components) and inertia ``I_h`` about its
centre in B's axes,

    m → m + m_h,    c → c + m_h r_h,    J → J + I_h + m_h (|r_h|² U − r_h r_hᵀ)

(parallel axes to O).  The modal invariants, the unit load sets and their motion
stiffness are those of the flexible body alone: the hub's inertia loads go straight
into the clamp.  :func:`with_hub` returns the model with these three invariants.

Loads act on the hub, so they are rigid-body loads: a force ``F`` at a point ``r_P``
of B (default O) is the resultant ``F`` and the torque ``r_P × F`` about O; a torque
is a couple.  Their components are given in B (``frame = "B"``) or N (``"N"``, then
``F_B = Cᵀ F_N`` with the attitude C of B at the instant).  Profiles: a table
(``t, x, y, z``, a C² cubic spline like the motion tables, covering the run) or a
pulse ``amplitude · (1 − cos 2πt/T)`` for ``0 ≤ t ≤ T``, 0 after (peak 2·amplitude,
impulse amplitude·T) along a unit axis.

Everything here is a pure function over arrays; :func:`sample_loads` evaluates all
loads at all the times of a run at once and :func:`generalized_loads` turns the
samples and the attitudes into the generalized forces ``(F, τ_O)`` of Eq. 39.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexbody.core.model import FlexibleBodyModel

__all__ = [
    "LOAD_KINDS",
    "LOAD_FRAMES",
    "Hub",
    "hub_invariants",
    "with_hub",
    "Pulse",
    "LoadTable",
    "HubLoad",
    "LoadSamples",
    "sample_loads",
    "generalized_loads",
    "load_time_scales",
]

#: ``[[loads]] kind`` values.
LOAD_KINDS = ("torque", "force")
#: ``[[loads]] frame`` values: B's axes or N's.
LOAD_FRAMES = ("B", "N")


@dataclass(frozen=True, eq=False)
class Hub:
    """A rigid hub attached to B.

    Attributes
    ----------
    mass : float
        ``m_h`` ≥ 0 [mass].
    centre : (3,) ndarray
        Its centre of mass in B [length].
    inertia : (3, 3) ndarray
        Inertia about its centre in B's axes [mass·length²], symmetric positive
        semi-definite (positive definite as read from a scene).
    """

    mass: float
    centre: np.ndarray
    inertia: np.ndarray


def hub_invariants(hub: Hub) -> tuple[float, np.ndarray, np.ndarray]:
    """The hub's mass, first moment about O and inertia about O.

    Returns
    -------
    mass : float  [mass]
    first_moment : (3,)  [mass·length]
    inertia : (3, 3)  [mass·length²], about O (parallel-axis theorem)
    """
    r = np.asarray(hub.centre, dtype=float)
    m = float(hub.mass)
    inertia = np.asarray(hub.inertia, dtype=float) + m * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return m, m * r, inertia


def with_hub(model: FlexibleBodyModel, hub: Hub | None) -> FlexibleBodyModel:
    """``model`` with the hub's mass, first moment and inertia added (itself if None).

    Parameters
    ----------
    model : FlexibleBodyModel
    hub : Hub or None

    Returns
    -------
    FlexibleBodyModel
        Same modes, load sets and motion stiffness; ``mass``, ``first_moment`` and
        ``inertia`` of body and hub together.
    """
    if hub is None:
        return model
    import dataclasses

    m, c, j = hub_invariants(hub)
    return dataclasses.replace(
        model,
        mass=model.mass + m,
        first_moment=model.first_moment + c,
        inertia=model.inertia + j,
    )


@dataclass(frozen=True, eq=False)
class Pulse:
    """``amplitude · (1 − cos 2πt/T) · axis`` for ``0 ≤ t ≤ T``, zero otherwise.

    Attributes
    ----------
    amplitude : float
        [force or force·length]; the peak is twice it, the impulse ``amplitude · T``.
    rise_time : float
        T > 0 [time].
    axis : (3,) ndarray
        Unit direction (normalized when read).
    """

    amplitude: float
    rise_time: float
    axis: np.ndarray

    def values(self, times: np.ndarray) -> np.ndarray:
        """The load at ``times`` (n,), (n, 3)."""
        t = np.asarray(times, dtype=float).reshape(-1)
        inside = (t >= 0.0) & (t <= self.rise_time)
        shape = np.where(inside, 1.0 - np.cos(2.0 * math.pi * t / self.rise_time), 0.0)
        return (self.amplitude * shape)[:, None] * np.asarray(self.axis, dtype=float)


@dataclass(frozen=True, eq=False)
class LoadTable:
    """A load from a table ``t, x, y, z``, interpolated by a C² cubic spline.

    Attributes
    ----------
    time : (m,) ndarray
        Strictly increasing, m ≥ 2, covering the run.
    values : (m, 3) ndarray
        Components at the sample times.
    file : Path or None
        The CSV file it was read from.
    """

    time: np.ndarray
    values_at_rows: np.ndarray
    file: Path | None = None

    def __post_init__(self) -> None:
        from .motion import table_interpolant  # built once: the table does not change

        object.__setattr__(self, "_spline", table_interpolant(self.time, self.values_at_rows))

    @property
    def coefficients(self) -> np.ndarray:
        """The spline's piecewise-cubic coefficients, (4, m − 1, 3) (scipy ``PPoly.c``)."""
        return self._spline.c

    def values(self, times: np.ndarray) -> np.ndarray:
        """The spline at ``times`` (n,) (clamped to the table's span), (n, 3)."""
        t = np.clip(np.asarray(times, dtype=float).reshape(-1), self.time[0], self.time[-1])
        return self._spline(t)


@dataclass(frozen=True, eq=False)
class HubLoad:
    """One load on the hub.

    Attributes
    ----------
    kind : str
        ``"torque"`` or ``"force"``.
    frame : str
        ``"B"`` or ``"N"``: the axes of its components.
    profile : Pulse or LoadTable
    point : (3,) ndarray
        Where a force acts, in B [length] (O for a torque: a couple has no point).
    """

    kind: str
    frame: str
    profile: Pulse | LoadTable
    point: np.ndarray

    def values(self, times: np.ndarray) -> np.ndarray:
        """Components at ``times`` in the load's own frame, (n, 3)."""
        return self.profile.values(times)


@dataclass(frozen=True)
class LoadSamples:
    """All hub loads sampled at n instants, split by the frame of their components.

    Attributes
    ----------
    body : (n, 6)
        Force and torque about O of the B-frame loads, B components.
    inertial_force : (n, k, 3)
        The k N-frame forces, N components.
    inertial_arm : (k, 3)
        Their points of application in B [length].
    inertial_torque : (n, 3)
        Sum of the N-frame torques, N components.
    """

    body: np.ndarray
    inertial_force: np.ndarray
    inertial_arm: np.ndarray
    inertial_torque: np.ndarray

    @property
    def has_inertial(self) -> bool:
        """True when some load has N components (the attitude enters)."""
        return self.inertial_force.shape[1] > 0 or bool(np.any(self.inertial_torque != 0.0))


def sample_loads(loads, times: np.ndarray) -> LoadSamples:
    """The loads at ``times`` (n,), each evaluated once for all the times.

    Parameters
    ----------
    loads : sequence of HubLoad
    times : (n,)  [time]

    Returns
    -------
    LoadSamples
    """
    t = np.asarray(times, dtype=float).reshape(-1)
    n = t.shape[0]
    body = np.zeros((n, 6))
    forces, arms = [], []
    torque_n = np.zeros((n, 3))
    for load in loads:
        value = load.values(t)
        if load.frame == "B":
            if load.kind == "force":
                body[:, 0:3] += value
                body[:, 3:6] += np.cross(np.asarray(load.point, dtype=float), value)
            else:
                body[:, 3:6] += value
        elif load.kind == "force":
            forces.append(value)
            arms.append(np.asarray(load.point, dtype=float))
        else:
            torque_n += value
    force_n = np.stack(forces, axis=1) if forces else np.zeros((n, 0, 3))
    arm = np.array(arms, dtype=float).reshape(-1, 3)
    return LoadSamples(
        body=body, inertial_force=force_n, inertial_arm=arm, inertial_torque=torque_n
    )


def generalized_loads(samples: LoadSamples, rotation: np.ndarray | None = None) -> np.ndarray:
    """Generalized forces ``(F, τ_O)`` of the samples, B components, (n, 6).

    Parameters
    ----------
    samples : LoadSamples
    rotation : (n, 3, 3) or None
        ``C`` (B components → N components) at the instants; needed when
        :attr:`LoadSamples.has_inertial`.

    Returns
    -------
    (n, 6)
        ``F = F_B + Σ Cᵀ F_N``, ``τ_O = τ_B + Σ r × (Cᵀ F_N) + Cᵀ τ_N``.
    """
    out = samples.body.copy()
    if not samples.has_inertial:
        return out
    if rotation is None:
        raise ValueError("loads with N components need the attitude of B")
    rot_t = np.swapaxes(np.asarray(rotation, dtype=float), 1, 2)
    force_b = np.einsum("nab,nkb->nka", rot_t, samples.inertial_force)
    out[:, 0:3] += force_b.sum(axis=1)
    out[:, 3:6] += np.cross(samples.inertial_arm[None], force_b).sum(axis=1)
    out[:, 3:6] += np.einsum("nab,nb->na", rot_t, samples.inertial_torque)
    return out


def load_time_scales(loads) -> list[tuple[float, str]]:
    """Time scales a fixed step must resolve: each pulse's rise time.

    A pulse ``1 − cos 2πt/T`` has period T (like the spin-up of Eq. 1).  A table's
    content is smooth by construction (a C² spline); its effect on the motion is
    what the step rule sees.

    Returns
    -------
    list of (period [time], words)
    """
    return [
        (
            float(load.profile.rise_time),
            f"the rise time T = {load.profile.rise_time:g} of load #{i}",
        )
        for i, load in enumerate(loads, start=1)
        if isinstance(load.profile, Pulse)
    ]
