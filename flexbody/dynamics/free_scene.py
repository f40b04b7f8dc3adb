"""Free scenes bound to a model and run: the body on its hub, B's motion an unknown.

A free scene (``[motion] type = "free"``, :mod:`flexbody.dynamics.free_scene_file`) is
bound to its model by :func:`bind_free`: the hub added to the body's rigid
invariants (:func:`flexbody.dynamics.hub.with_hub`), the held DOFs as B speeds, B's
initial speeds, and an **estimate of B's motion** for the time-step rule — the motion
of the body taken rigid (q ≡ 0) under the same holds and loads
(:func:`estimate_motion`), with each load pulse's rise time as a time scale to
resolve.  :func:`simulate_theory` runs one theory by
:func:`flexbody.dynamics.simulate.simulate_free`.

What a free run adds to the results (:mod:`flexbody.dynamics.results` calls these):
B's state — O in N, its velocity in N's axes, ω in B's axes, the quaternion — and the
loads the support applies on the held DOFs (:func:`hold_loads`: ``hold_fx..fz`` along
N's axes, ``hold_mx..mz`` about b1, b2, b3 at O), :func:`free_columns` for the CSV,
:func:`write_free_group` / :func:`write_free_motion` for ``results.h5``, the momentum
and energy balances (:func:`balances`, :func:`drift_lines` for the summary), the
motion of B a run actually had (:func:`run_motion`, for the verdicts) and a check
that the step resolved it (:func:`step_warning`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexbody.core.model import FlexibleBodyModel

from .free_scene_file import FreeMotion
from .hub import LoadTable, Pulse, generalized_loads, load_time_scales, sample_loads, with_hub
from .kinematics import quaternion_to_matrix
from .motion import TabulatedMotion

__all__ = [
    "FREE_STATE_COLUMNS",
    "HOLD_COLUMNS",
    "EstimatedMotion",
    "FreeBinding",
    "SINGULAR_SHARE",
    "bind_free",
    "check_rigid_mass",
    "estimate_motion",
    "simulate_theory",
    "motion_of_run",
    "run_motion",
    "hold_loads",
    "free_column_names",
    "free_columns",
    "balances",
    "drift_lines",
    "step_warning",
    "write_free_group",
    "write_free_motion",
]

#: B's state in the results CSV of a free run: O in N, its velocity (N's axes), ω (B's axes).
FREE_STATE_COLUMNS: tuple[str, ...] = (
    "B_x",
    "B_y",
    "B_z",
    "B_vx",
    "B_vy",
    "B_vz",
    "B_wx",
    "B_wy",
    "B_wz",
)
#: The support's loads on the held DOFs, by DOF (x, y, z, rx, ry, rz).
HOLD_COLUMNS: dict[str, str] = {
    "x": "hold_fx",
    "y": "hold_fy",
    "z": "hold_fz",
    "rx": "hold_mx",
    "ry": "hold_my",
    "rz": "hold_mz",
}
#: Samples of the rigid-motion estimate.
_ESTIMATE_SAMPLES = 1001


@dataclass(frozen=True, eq=False)
class EstimatedMotion(TabulatedMotion):
    """B's motion estimated before a free run (a table of v, ω), with the time scales
    of its loads (:func:`flexbody.dynamics.hub.load_time_scales`) for the step rule."""

    time_scales: tuple = ()


@dataclass(frozen=True, eq=False)
class FreeBinding:
    """A free scene bound to its model.

    Attributes
    ----------
    motion : FreeMotion
    model : FlexibleBodyModel
        The body (truncated to the scene's modes) with the hub's invariants added.
    axes : tuple of int
        Held B speeds (indices into ``v1, v2, v3, w1, w2, w3``).
    initial_speeds : (6,)
        ``(v, ω)`` at t = 0, B components.
    estimate : EstimatedMotion
        B's motion with the body taken rigid: what the time-step rule sees.
    """

    motion: FreeMotion
    model: FlexibleBodyModel
    axes: tuple[int, ...]
    initial_speeds: np.ndarray
    estimate: EstimatedMotion


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` of two 3-vectors, written out (np.cross costs ~20 µs a call)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _rigid_rates(model, axes, free, values, rates, speeds, gen):
    """``u̇`` of the rigid rows of Eq. 39 (q ≡ 0) with the held speeds set, (6,) and the speeds.

    ``M_rr = [[m U, −[c×]], [[c×], J]]``, ``f_r = (F, τ_O) − (m ω×v + ω×(ω×c),
    c×(ω×v) + ω×Jω)``: the rows of :func:`flexbody.dynamics.equations.mass_matrix` and
    ``velocity_terms`` at ``q = q̇ = 0``.
    """
    u = np.array(speeds, dtype=float)
    u[list(axes)] = values
    v, w = u[0:3], u[3:6]
    c, j, m = model.first_moment, model.inertia, model.mass
    cx = _skew(c)
    mass = np.block([[m * np.eye(3), -cx], [cx, j]])
    wxv = _cross(w, v)
    f = gen - np.concatenate([m * wxv + _cross(w, _cross(w, c)), _cross(c, wxv) + _cross(w, j @ w)])
    ud = np.zeros(6)
    ud[list(axes)] = rates
    if free:
        rhs = f[free] - mass[np.ix_(free, list(axes))] @ rates
        ud[free] = np.linalg.solve(mass[np.ix_(free, free)], rhs)
    return u, ud


def estimate_motion(
    model: FlexibleBodyModel, motion: FreeMotion, axes: tuple[int, ...], duration: float
) -> EstimatedMotion:
    """B's motion over the run with the body taken rigid (q ≡ 0), as a table.

    The rigid rows of Eq. 39 (``M_rr u̇_r = f_r``, the body and hub together) under the
    same holds, prescribed speeds and loads, integrated by scipy's RK45 (rtol 1e-6,
    steps at most a quarter of each pulse's rise time) and sampled at 1001 times.
    Only the time-step rule reads it (the peak spin, the loads' time scales).

    Parameters
    ----------
    model : FlexibleBodyModel
        Body and hub (:func:`~flexbody.dynamics.hub.with_hub`).
    motion : FreeMotion
    axes : tuple of int
        Held B speeds.
    duration : float  [time]
    """
    from scipy.integrate import solve_ivp

    free = [i for i in range(6) if i not in axes]
    u0 = motion.initial_speeds()
    held0 = u0[list(axes)]

    def held(t):
        if motion.prescribed is None or not axes:
            return held0, np.zeros(len(axes))
        state = motion.prescribed.state(float(t))
        values = np.concatenate([state.velocity, state.angular_velocity])
        rates = np.concatenate([state.velocity_rate, state.angular_acceleration])
        return values[list(axes)], rates[list(axes)]

    def rate(t, y):
        att = y[0:4] / np.linalg.norm(y[0:4])
        samples = sample_loads(motion.loads, np.array([t]))
        gen = generalized_loads(samples, quaternion_to_matrix(att)[None])[0]
        values, rates = held(t)
        speeds, ud = _rigid_rates(model, axes, free, values, rates, y[4:10], gen)
        w = speeds[3:6]
        qdot = 0.5 * np.array(
            [
                -att[1] * w[0] - att[2] * w[1] - att[3] * w[2],
                att[0] * w[0] + att[2] * w[2] - att[3] * w[1],
                att[0] * w[1] + att[3] * w[0] - att[1] * w[2],
                att[0] * w[2] + att[1] * w[1] - att[2] * w[0],
            ]
        )
        return np.concatenate([qdot, ud])

    scales = load_time_scales(motion.loads)
    max_step = min([duration / 50.0] + [period / 4.0 for period, _ in scales])
    times = np.linspace(0.0, duration, _ESTIMATE_SAMPLES)
    y0 = np.concatenate([motion.initial_attitude, u0])
    sol = solve_ivp(
        rate, (0.0, duration), y0, t_eval=times, rtol=1e-6, atol=1e-9, max_step=max_step
    )
    if not sol.success:  # the estimate only sets the step: fall back to the initial rates
        speeds = np.tile(u0, (times.shape[0], 1))
    else:
        speeds = sol.y[4:10].T.copy()
        if axes:  # the held speeds as prescribed (not integrated)
            if motion.prescribed is None:
                speeds[:, list(axes)] = held0
            else:
                hist = motion.prescribed.states(times)
                table = np.concatenate([hist.velocity, hist.angular_velocity], axis=1)
                speeds[:, list(axes)] = table[:, list(axes)]
    return EstimatedMotion(
        time=times,
        velocity=speeds[:, 0:3],
        angular_velocity=speeds[:, 3:6],
        time_scales=tuple(scales),
    )


#: A free combination of B's speeds whose rigid mass (body and hub) is below this share
#: of the largest one (each speed scaled by its own diagonal entry) is refused as
#: singular: nothing resists accelerating it, and the equations cannot be solved for it.
SINGULAR_SHARE = 1e-9
_SPEED_WORDS = (
    "translation along b1",
    "translation along b2",
    "translation along b3",
    "rotation about b1",
    "rotation about b2",
    "rotation about b3",
)
_FIXED_OF_SPEED = ("x", "y", "z", "rx", "ry", "rz")


def check_rigid_mass(motion: FreeMotion, model: FlexibleBodyModel) -> None:
    """Refuse a free scene whose free speeds have a singular rigid mass matrix.

    ``M_rr = [[m U, −[c×]], [[c×], J]]`` of the body and hub together, restricted to
    the free speeds, must be positive definite: a beam without rotary inertia has no
    inertia about its own axis, and with nothing held about that axis and no hub the
    equations of motion cannot be solved (``J₁₁ = 0``).  Each speed is scaled by its
    diagonal entry; a diagonal entry or an eigenvalue of the scaled matrix below
    :data:`SINGULAR_SHARE` of the largest is singular.

    Parameters
    ----------
    motion : FreeMotion
    model : FlexibleBodyModel
        Body and hub (:func:`~flexbody.dynamics.hub.with_hub`).

    Raises
    ------
    SceneError
        Naming the speed (or combination) without inertia, its value and the fix.
    """
    from flexbody.core.errors import SceneError

    free = [i for i in range(6) if i not in set(motion.held_speeds)]
    if not free:
        return
    m, c, j = float(model.mass), np.asarray(model.first_moment), np.asarray(model.inertia)
    mass = np.block([[m * np.eye(3), -_skew(c)], [_skew(c), j]])
    block = mass[np.ix_(free, free)]
    diag = np.diag(block).copy()
    units = model.units
    hub = (
        "no [hub]"
        if motion.hub is None
        else f"hub mass {motion.hub.mass:g}, inertia diagonal "
        f"{np.round(np.diag(np.asarray(motion.hub.inertia)), 6).tolist()}"
    )
    fix = (
        'hold that DOF (fixed = [..., "{held}"] in [motion]), give a [hub] with mass and '
        "inertia about it, or give the body inertia there (rotary_inertia = true for a beam, "
        "a lumped mass off its axis)"
    )
    rotational = [k for k, i in enumerate(free) if i >= 3]
    translational = [k for k, i in enumerate(free) if i < 3]
    for group, scale in ((rotational, np.max(np.diag(j))), (translational, m)):
        for k in group:
            if diag[k] <= SINGULAR_SHARE * max(scale, 0.0) or diag[k] <= 0.0:
                i = free[k]
                value = f"{diag[k]:.4g} {units.mass}" + (f"·{units.length}²" if i >= 3 else "")
                raise SceneError(
                    f'scene file {motion.scene_path}: [motion] type = "free": the '
                    f"{_SPEED_WORDS[i]} is free but the rigid {'inertia' if i >= 3 else 'mass'} "
                    f"of body and hub for it is {value} (body and hub: inertia about O diagonal "
                    f"{np.round(np.diag(j), 6).tolist()}, mass {m:g}; {hub}): nothing resists "
                    "it and the equations of motion are singular; fix: "
                    + fix.format(held=_FIXED_OF_SPEED[i])
                )
    root = 1.0 / np.sqrt(diag)
    scaled = block * root[:, None] * root[None, :]
    values, vectors = np.linalg.eigh(scaled)
    if values[0] > SINGULAR_SHARE * values[-1]:
        return
    vector = vectors[:, 0] * root
    vector /= np.max(np.abs(vector))
    vector *= np.sign(vector[np.flatnonzero(np.abs(vector) > 1e-6)[0]])  # first one positive
    parts = " + ".join(
        f"{vector[k]:.3g} × {_SPEED_WORDS[i]}" for k, i in enumerate(free) if abs(vector[k]) > 1e-6
    )
    raise SceneError(
        f'scene file {motion.scene_path}: [motion] type = "free": the rigid mass matrix of '
        f"body and hub on the free DOFs is singular (eigenvalue {values[0]:.3g} of "
        f"{values[-1]:.3g} after scaling): the combination {parts} has no inertia (mass {m:g}, "
        f"first moment {np.round(c, 6).tolist()}, inertia about O diagonal "
        f"{np.round(np.diag(j), 6).tolist()}; {hub}); fix: hold one of these DOFs in fixed, or "
        "give a [hub] with mass and inertia"
    )


def bind_free(motion: FreeMotion, model: FlexibleBodyModel, duration: float) -> FreeBinding:
    """Bind a free scene's motion to its (truncated) model.

    Returns
    -------
    FreeBinding

    Raises
    ------
    SceneError
        When the free speeds have no rigid inertia (:func:`check_rigid_mass`).
    """
    full = with_hub(model, motion.hub)
    check_rigid_mass(motion, full)
    axes = tuple(motion.held_speeds)
    return FreeBinding(
        motion=motion,
        model=full,
        axes=axes,
        initial_speeds=motion.initial_speeds(),
        estimate=estimate_motion(full, motion, axes, duration),
    )


def simulate_theory(scene, motion_stiffness: bool):
    """One theory of a bound free scene, :func:`~flexbody.dynamics.simulate.simulate_free`.

    Parameters
    ----------
    scene : flexbody.dynamics.scene.Scene
        With ``scene.free`` set (:func:`bind_free`).
    motion_stiffness : bool
        Present (True) or conventional (False) theory.

    Returns
    -------
    SimulationResult
    """
    from .simulate import simulate_free

    binding = scene.free
    motion = binding.motion
    settings = scene.integrator
    return simulate_free(
        binding.model,
        scene.duration,
        initial_speeds=binding.initial_speeds,
        motion_stiffness=motion_stiffness,
        method=settings.method,
        dt=scene.time_step.dt,
        loads=motion.loads,
        prescribed_axes=binding.axes,
        prescribed_motion=motion.prescribed,
        initial_attitude=motion.initial_attitude,
        initial_position=motion.initial_position,
        damping_ratio=scene.damping_ratio,
        rtol=settings.rtol,
        atol=settings.atol,
        output_interval=settings.output_interval,
    )


def motion_of_run(scene, result):
    """The motion of B that a theory's run had: the scene's prescribed motion, or for a free
    scene the run's own (:func:`run_motion`) — what its A_k(t), and so its stress, follow."""
    return run_motion(result) if scene.is_free else scene.motion


def run_motion(result) -> TabulatedMotion:
    """The motion of B a free run had (v, ω at its output times; a diverged sample
    counts as 0), for the verdicts: Campbell crossings and the excited load sets."""
    speeds = np.nan_to_num(np.asarray(result.speeds, dtype=float), nan=0.0, posinf=0.0, neginf=0.0)
    return TabulatedMotion(
        time=np.asarray(result.t, dtype=float),
        velocity=speeds[:, 0:3],
        angular_velocity=speeds[:, 3:6],
    )


def hold_loads(motion: FreeMotion, result) -> tuple[list[str], np.ndarray]:
    """The support's loads on the held DOFs of a free run.

    ``hold_f<x|y|z>``: the force on the body at O along N's axis of a held
    translation (N components of the reaction); ``hold_m<x|y|z>``: the torque about
    O about b1, b2 or b3 of a held rotation (B components).

    Returns
    -------
    names : list of str
        In the order x, y, z, rx, ry, rz of the held DOFs.
    values : (nt, len(names))  [force, force·length]
    """
    rot = quaternion_to_matrix(result.attitude)
    force_n = np.einsum("nab,nb->na", rot, result.hub_force)
    names, columns = [], []
    for i, dof in enumerate(("x", "y", "z")):
        if dof in motion.fixed:
            names.append(HOLD_COLUMNS[dof])
            columns.append(force_n[:, i])
    for i, dof in enumerate(("rx", "ry", "rz")):
        if dof in motion.fixed:
            names.append(HOLD_COLUMNS[dof])
            columns.append(result.hub_torque[:, i])
    values = np.column_stack(columns) if columns else np.zeros((result.t.shape[0], 0))
    return names, values


def _state_columns(result) -> np.ndarray:
    rot = quaternion_to_matrix(result.attitude)
    velocity_n = np.einsum("nab,nb->na", rot, result.speeds[:, 0:3])
    return np.column_stack([result.position, velocity_n, result.speeds[:, 3:6]])


def free_column_names(motion: FreeMotion) -> list[str]:
    """Names of the columns a free run adds to its results CSV (:func:`free_columns`)."""
    return list(FREE_STATE_COLUMNS) + [HOLD_COLUMNS[dof] for dof in motion.fixed]


def free_columns(motion: FreeMotion, result) -> tuple[list[str], np.ndarray]:
    """Columns a free run adds to its results CSV: :data:`FREE_STATE_COLUMNS`, then the
    hold loads (:func:`hold_loads`), (nt, 9 + held)."""
    names, holds = hold_loads(motion, result)
    return list(FREE_STATE_COLUMNS) + names, np.column_stack([_state_columns(result), holds])


def balances(result, mass: float | None = None) -> dict[str, np.ndarray]:
    """Linear momentum, angular momentum (about N's origin) and energy balances of a run.

    Each is the quantity's change since t = 0 less what the loads put in (impulse,
    angular impulse, work; applied and support loads alike), so zero up to the
    integration error; ``*_scale`` is the largest size of the quantity over the run —
    for the linear momentum at least ``mass`` × the largest speed of O, the momentum
    the parts of a body whose centre of mass is at rest still carry.

    Returns
    -------
    dict
        ``linear`` (nt, 3), ``angular`` (nt, 3), ``energy`` (nt,) and their scales.
    """
    e = result.energy

    def vector(prefix):
        return np.column_stack([e[f"{prefix}{a}"] for a in (1, 2, 3)])

    lin, ang = vector("linear_momentum_N"), vector("angular_momentum_N")
    lin_bal = lin - lin[0] - vector("impulse_N")
    ang_bal = ang - ang[0] - vector("angular_impulse_N")
    total = e["kinetic"] + e["strain"]
    return {
        "linear": lin_bal,
        "angular": ang_bal,
        "energy": np.asarray(e["balance"], dtype=float),
        "linear_scale": max(
            float(np.max(np.linalg.norm(lin, axis=1))),
            0.0
            if mass is None
            else mass * float(np.max(np.linalg.norm(result.speeds[:, :3], axis=1))),
        ),
        "angular_scale": float(np.max(np.linalg.norm(ang, axis=1))),
        "energy_scale": float(np.max(np.abs(total))),
    }


def _relative(values: np.ndarray, scale: float, unit: str) -> str:
    size = float(np.max(np.abs(values))) if values.size else 0.0
    if not math.isfinite(size):
        return "not finite (the response diverged)"
    if scale <= 0.0:
        return f"{size:.3g} {unit} (the quantity is zero)"
    return f"{size / scale:.3g} of its largest value {scale:.4g} {unit}"


def drift_lines(scene, theory: str, result) -> list[str]:
    """Summary lines of a free run: the three balances, each relative to its scale."""
    bal = balances(result, scene.free.model.mass)
    u = scene.model.units
    momentum = f"{u.mass}·{u.length}/{u.time}"
    angular = f"{u.mass}·{u.length}²/{u.time}"
    energy = f"{u.force}·{u.length}"
    return [
        f"  drift [{theory}] (change less impulse/work of all loads, largest over the run):",
        "    linear momentum (N's axes): "
        + _relative(bal["linear"], bal["linear_scale"], momentum),
        "    angular momentum (about N's origin): "
        + _relative(bal["angular"], bal["angular_scale"], angular),
        f"    energy (kinetic + strain): {_relative(bal['energy'], bal['energy_scale'], energy)}",
    ]


def step_warning(scene, result) -> str | None:
    """A warning when the run's own peak spin needs a smaller step than it took.

    The step was chosen (or checked) against the rigid-motion estimate
    (:func:`estimate_motion`); the flexible body's spin can exceed it.
    """
    from .step_limit import time_step_limit

    dt = result.info.get("dt")
    if dt is None or not np.all(np.isfinite(result.speeds)):
        return None
    limit, why = time_step_limit(
        scene.model, run_motion(result), scene.duration, scene.integrator.method
    )
    if limit is None or dt <= limit * (1.0 + 1e-9):
        return None
    return (
        f"scene file {scene.path}: the run's motion needs dt ≤ {limit:.4g} ({why}), but it "
        f"stepped with dt = {dt:.4g} (chosen for the rigid-body estimate of B's motion): "
        "rerun with --dt at most that"
    )


def write_free_motion(group, motion: FreeMotion, units) -> None:
    """The free motion's settings into ``/motion`` of ``results.h5``."""
    import h5py

    group.attrs["fixed"] = np.array(list(motion.fixed), dtype=h5py.string_dtype())
    group.attrs["initial_velocity"] = motion.initial_velocity
    group.attrs["initial_rates"] = motion.initial_rates
    group.attrs["initial_attitude"] = motion.initial_attitude
    group.attrs["initial_position"] = motion.initial_position
    if motion.prescribed_file is not None:
        group.attrs["prescribed"] = str(motion.prescribed_file)
    if motion.hub is not None:
        hub = group.create_group("hub")
        hub.attrs["mass"] = motion.hub.mass
        hub.attrs["centre"] = motion.hub.centre
        hub.attrs["inertia"] = motion.hub.inertia
        hub.attrs["units"] = f"{units.mass}, {units.length}, {units.mass}*{units.length}^2"
    for i, load in enumerate(motion.loads, start=1):
        g = group.create_group(f"load_{i}")
        g.attrs["kind"] = load.kind
        g.attrs["frame"] = load.frame
        g.attrs["point"] = load.point
        if isinstance(load.profile, Pulse):
            g.attrs["pulse_amplitude"] = load.profile.amplitude
            g.attrs["pulse_rise_time"] = load.profile.rise_time
            g.attrs["pulse_axis"] = load.profile.axis
        elif isinstance(load.profile, LoadTable):
            g.attrs["table"] = str(load.profile.file)
            g.create_dataset("t", data=load.profile.time)
            g.create_dataset("values", data=load.profile.values_at_rows)


def write_free_group(group, motion: FreeMotion, result, units, mass: float | None = None) -> None:
    """B's state, the quaternion and the hold loads of one theory's run into ``group``."""
    length, time, force = units.length, units.time, units.force
    rot = quaternion_to_matrix(result.attitude)
    free = group.create_group("B")
    free.create_dataset("position", data=result.position).attrs["units"] = length
    free["position"].attrs["frame"] = "N"
    velocity = free.create_dataset(
        "velocity", data=np.einsum("nab,nb->na", rot, result.speeds[:, 0:3])
    )
    velocity.attrs.update({"units": f"{length}/{time}", "frame": "N"})
    omega = free.create_dataset("angular_velocity", data=result.speeds[:, 3:6])
    omega.attrs.update({"units": f"rad/{time}", "frame": "B"})
    quat = free.create_dataset("quaternion", data=result.attitude)
    quat.attrs.update({"units": "1", "convention": "B in N, scalar first [w, x, y, z]"})
    names, values = hold_loads(motion, result)
    hold = group.create_group("hold")
    import h5py

    hold.attrs["names"] = np.array(names, dtype=h5py.string_dtype())
    for name, column in zip(names, values.T, strict=True):
        unit = force if name.startswith("hold_f") else f"{force}*{length}"
        frame = "N" if name.startswith("hold_f") else "B"
        ds = hold.create_dataset(name, data=column)
        ds.attrs.update({"units": unit, "frame": frame})
    bal = balances(result, mass)
    drift = group.create_group("balance")
    for key in ("linear", "angular", "energy"):
        ds = drift.create_dataset(key, data=bal[key])
        ds.attrs["scale"] = bal[f"{key}_scale"]
