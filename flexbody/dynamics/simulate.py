"""Simulation drivers: prescribed motion of B, and free (or partly free) motion.

* :func:`simulate_prescribed` — the motion of the frame B is given (e.g. the
  paper's spin-up, Eq. 1); the modal equations are linear with time-varying
  coefficients, and the six rigid-body rows give the hub force and torque
  that drive the motion.
* :func:`simulate_free` — B's six speeds are unknowns (Kane's equations
  39–40 with the quaternion and position kinematics), under optional external
  force/torque; any subset of the six rigid speeds can instead be prescribed
  (``prescribed_axes``), which makes the body e.g. spin at a motor-driven rate
  about one axis while free about the others.  The support then supplies
  exactly the generalized constraint forces of the prescribed speeds (the hub
  loads of the result).

Both return a :class:`SimulationResult` with the energy and momentum
bookkeeping: kinetic energy, strain energy, work of applied and hub loads,
energy dissipated by modal damping, and their ``balance`` (zero up to the
integration error).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from flexbody.core.errors import SceneError
from flexbody.core.model import FlexibleBodyModel

from . import equations as eqs
from . import free_motion as fm
from .integrators import (
    KERNELS,
    PATHS,
    SCIPY_METHODS,
    KernelUnavailableError,
    generalized_alpha,
    solve_ivp_reference,
    time_grid,
)
from .kinematics import frame_history
from .motion import ConstantRates
from .step_kernel import DISABLE_COMPILED_ENV, DISABLE_ENV, c_steps, numba_steps
from .step_limit import choose_time_step, memory_limit, run_memory_bytes, run_samples

__all__ = [
    "SimulationResult",
    "PRESCRIBED_METHODS",
    "FREE_METHODS",
    "PATHS",
    "KERNELS",
    "RIGID_SPEED_NAMES",
    "simulate_prescribed",
    "simulate_free",
]

#: Integration methods of :func:`simulate_prescribed`.
PRESCRIBED_METHODS = ("generalized-alpha", *SCIPY_METHODS)
#: Integration methods of :func:`simulate_free`.
FREE_METHODS = ("implicit-midpoint", *SCIPY_METHODS)
#: Names accepted in ``prescribed_axes`` (index 0..5 also accepted).
RIGID_SPEED_NAMES = ("v1", "v2", "v3", "w1", "w2", "w3")


@dataclass(frozen=True)
class SimulationResult:
    """Time histories of one simulation (B components throughout).

    Attributes
    ----------
    t : (nt,)
        Output times [time].
    q : (nt, ν)
        Modal coordinates.
    qdot : (nt, ν)
        Modal speeds.
    hub_force : (nt, 3)
        Force the support applies to the body at O [force].
    hub_torque : (nt, 3)
        Torque the support applies about O [force·length].
    energy : dict of str to (nt,) arrays
        ``kinetic``, ``strain``, ``work`` (= ``work_hub`` + ``work_applied``),
        ``work_hub``, ``work_applied`` (external force/torque and modal
        forces), ``dissipated`` (modal damping) — for the fixed-step
        generalized-α run these three are trapezoidal sums over the stored
        output times, so keep the output dense for a tight balance; the
        adaptive methods integrate them with the state — ``balance`` (kinetic +
        strain + dissipated − work − initial energy; zero up to integration
        error), momenta ``linear_momentum_B1..3`` and
        ``angular_momentum_B1..3`` (about O, B components), and for free
        motion ``linear_momentum_N1..3``, ``angular_momentum_N1..3`` (about
        the origin of N, N components).
    info : dict
        ``method``, ``dt`` (None for adaptive methods), ``motion_stiffness``,
        ``theory`` (``present``/``conventional``), ``n_modes``, ``n_steps``,
        ``n_rhs_evaluations``, ``wall_time_s`` (prescribed motion: split
        into ``integration_s`` and ``outputs_s``), ``path``, ``rtol``/``atol`` or
        ``rho_inf``, ``damping_ratio``, ``formulation``.
    speeds : (nt, 6) or None
        ``u1..u6 = (v, ω)`` for free motion.
    speed_rates : (nt, 6) or None
        ``u̇1..u̇6`` for free motion (B components of the rates).
    attitude : (nt, 4) or None
        Quaternion of B in N, scalar first (free motion).
    position : (nt, 3) or None
        Position of O in N, N components (free motion).
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    hub_force: np.ndarray
    hub_torque: np.ndarray
    energy: dict
    info: dict
    speeds: np.ndarray | None = None
    speed_rates: np.ndarray | None = None
    attitude: np.ndarray | None = None
    position: np.ndarray | None = None


# ------------------------------------------------------------- validation
def _check_positive(name: str, value, allow_none: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SceneError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x) or x <= 0.0:
        raise SceneError(f"{name} must be positive and finite, got {value!r}")
    return x


def _check_vector(name: str, value, size: int, default=0.0) -> np.ndarray:
    if value is None:
        return np.full(size, float(default))
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (size,):
        raise SceneError(f"{name} must have {size} entries, got shape {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise SceneError(f"{name} contains NaN or Inf")
    return arr


def _check_damping(damping_ratio, nu: int) -> np.ndarray:
    zeta = np.asarray(damping_ratio, dtype=float)
    if zeta.ndim > 1 or (zeta.ndim == 1 and zeta.shape[0] != nu):
        raise SceneError(f"damping_ratio must be a number or {nu} numbers (one per mode)")
    if not np.all(np.isfinite(zeta)) or np.any(zeta < 0):
        raise SceneError(f"damping_ratio must be finite and ≥ 0, got {damping_ratio!r}")
    return np.broadcast_to(zeta, (nu,)).copy()


def _check_method(method: str, allowed: Sequence[str]) -> str:
    if method not in allowed:
        raise SceneError(f"unknown integration method {method!r}; choose one of {list(allowed)}")
    return method


def _check_path(path: str) -> str:
    if path not in PATHS:
        raise SceneError(f"unknown code path {path!r}; choose one of {list(PATHS)}")
    return path


def _check_kernel(kernel: str) -> str:
    if kernel not in KERNELS:
        raise SceneError(f"kernel must be one of {', '.join(KERNELS)}; got {kernel!r}")
    if kernel == "numba" and numba_steps() is None:
        raise KernelUnavailableError(
            f"kernel='numba': numba is not available (pip install numba, unset {DISABLE_ENV}); "
            "kernel='auto' uses the compiled loop where it is installed and falls back to numpy"
        )
    if kernel == "c" and c_steps() is None:
        raise KernelUnavailableError(
            "kernel='c': the C step loop flexbody.dynamics._compiled_loops is not built (it "
            "is compiled by `pip install -e .` or `pip install flexbody` where a C compiler "
            f"is present; unset {DISABLE_COMPILED_ENV}); kernel='auto' falls back to numba "
            "or numpy"
        )
    return kernel


def _check_model(model) -> None:
    if not isinstance(model, FlexibleBodyModel):
        raise SceneError(f"model must be a FlexibleBodyModel, got {type(model).__name__}")


def _chosen_step(
    model, motion, t_end: float, method: str, rho_inf: float, output_interval: float | None
) -> tuple[float, str]:
    """The policy's step (:func:`~flexbody.dynamics.step_limit.choose_time_step`) and reason."""
    choice = choose_time_step(
        model, motion, t_end, method=method, rho_inf=rho_inf, output_interval=output_interval
    )
    return choice.dt, choice.reason


def _check_run_size(
    who: str,
    t_end: float,
    dt: float,
    output_interval: float | None,
    method: str,
    n_modes: int,
    free: bool,
    dt_reason: str | None,
) -> None:
    """Refuse a run whose steps and stored outputs would not fit in memory, before any
    array is allocated (:func:`~flexbody.dynamics.step_limit.run_memory_bytes` against
    :func:`~flexbody.dynamics.step_limit.memory_limit`)."""
    n_steps, n_samples = run_samples(t_end, dt, output_interval, method)
    need = run_memory_bytes(n_steps, n_samples, n_modes, free=free)
    limit, available, fraction = memory_limit()
    if need <= limit:
        return
    chosen = f" (dt chosen by the step rule: {dt_reason})" if dt_reason else ""
    steps = f"{n_steps:.4g} steps and " if n_steps else ""
    raise SceneError(
        f"{who}: t_end = {t_end:g} with dt = {dt:.4g}{chosen} is {steps}{n_samples:.4g} stored "
        f"samples, about {need / 2**30:.3g} GB, more than {fraction:.0%} of the "
        f"{available / 2**30:.3g} GB available; fix: a larger dt, a larger output_interval "
        "or a shorter t_end"
    )


def _output_stride(output_interval: float | None, step: float) -> int:
    """Steps between stored samples; says so when ``output_interval`` is not a whole
    number of steps (the samples then lie ``stride · step`` apart, not as asked)."""
    if output_interval is None:
        return 1
    stride = max(1, int(round(output_interval / step)))
    if abs(stride * step - output_interval) > 1e-6 * output_interval:
        warnings.warn(
            f"output_interval {output_interval:.6g} is not a whole number of time steps of "
            f"{step:.6g}: the results are stored every {stride} steps, "
            f"{stride * step:.6g} apart (and at the end); fix: an output_interval that is "
            "a multiple of the step, or a dt that divides it",
            stacklevel=3,
        )
    return stride


def _subsample(nt: int, stride: int) -> np.ndarray:
    idx = np.arange(0, nt, stride)
    if idx[-1] != nt - 1:
        idx = np.append(idx, nt - 1)
    return idx


def _cumulative_trapezoid(t: np.ndarray, power: np.ndarray) -> np.ndarray:
    out = np.zeros_like(power)
    out[1:] = np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))
    return out


def _momentum_entries(energy: dict, prefix: str, values: np.ndarray) -> None:
    for a in range(3):
        energy[f"{prefix}{a + 1}"] = values[:, a]


# ------------------------------------------------------------ prescribed
def simulate_prescribed(
    model: FlexibleBodyModel,
    motion,
    t_end: float,
    *,
    motion_stiffness: bool = True,
    method: str = "generalized-alpha",
    dt: float | None = None,
    rho_inf: float = 0.9,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    damping_ratio=0.0,
    q0=None,
    qdot0=None,
    output_interval: float | None = None,
    modal_force: Callable[[float], np.ndarray] | None = None,
    path: str = "fast",
    kernel: str = "auto",
) -> SimulationResult:
    """Response of the body to a prescribed motion of its frame B.

    Parameters
    ----------
    model : FlexibleBodyModel
    motion : object with ``state(t) -> FrameState``
        Motion of B (``SpinUp``, ``ConstantRates``, ``TabulatedMotion``, …).
    t_end : float
        End time [time], > 0 (the run starts at t = 0).
    motion_stiffness : bool
        True: present theory; False: conventional theory (no motion stiffness).
    method : str
        ``"generalized-alpha"`` (fixed step) or a scipy method
        (``RK45``, ``DOP853``, ``Radau``, ``BDF``, ``LSODA``; adaptive).
    dt : float or None
        Fixed step (generalized-α) or output spacing (scipy methods) [time];
        default: :func:`~flexbody.dynamics.step_limit.choose_time_step` (no
        tolerance; ``info["dt_reason"]`` says why).
    rho_inf : float
        Generalized-α spectral radius at infinite frequency, in [0, 1].
    rtol, atol : float
        Tolerances of the scipy methods.
    damping_ratio : float or (ν,)
        Modal damping ratios ζ_i ≥ 0.
    q0, qdot0 : (ν,) or None
        Initial modal coordinates and speeds (default 0).
    output_interval : float or None
        Spacing of stored output [time] (default: every step).
    modal_force : callable ``t -> (ν,)`` or None
        External modal forces ``Φᵀ f_ext``.
    path : str
        The generalized-α loop (:func:`~flexbody.dynamics.integrators.generalized_alpha`):
        ``"fast"``: the motion and every time-dependent matrix built for all
        steps at once, the step loop of ``kernel``; ``"reference"``: one step at
        a time (the system at one balance time, one ν × ν solve).  Same scheme,
        same answers to round-off (tested).  The adaptive methods have one path
        (``path`` is recorded, nothing else); the outputs are evaluated at all
        samples at once either way.
    kernel : str
        Step loop of the fast generalized-α path: ``"auto"`` (the C loop where it is
        built, else numba where it pays, else numpy), ``"c"`` or ``"numba"`` (required:
        an error if missing) or ``"numpy"``.  ``info["kernel"]`` says which ran.

    Returns
    -------
    SimulationResult
        ``speeds``, ``attitude``, ``position`` are None.

    Raises
    ------
    SceneError
        On invalid input.
    """
    _check_model(model)
    if not callable(getattr(motion, "state", None)):
        raise SceneError("motion must have a state(t) method returning a FrameState")
    t_end = _check_positive("t_end", t_end)
    dt = _check_positive("dt", dt, allow_none=True)
    output_interval = _check_positive("output_interval", output_interval, allow_none=True)
    method = _check_method(method, PRESCRIBED_METHODS)
    path = _check_path(path)
    kernel = _check_kernel(kernel)
    if not (isinstance(rho_inf, int | float) and 0.0 <= rho_inf <= 1.0):
        raise SceneError(f"rho_inf must lie in [0, 1], got {rho_inf!r}")
    rtol = _check_positive("rtol", rtol)
    atol = _check_positive("atol", atol)
    nu = model.n_modes
    zeta = _check_damping(damping_ratio, nu)
    q_init = _check_vector("q0", q0, nu)
    qd_init = _check_vector("qdot0", qdot0, nu)
    terms = eqs.body_terms(model, motion_stiffness=motion_stiffness, damping_ratio=zeta)

    dt_reason = None
    if dt is None:
        dt, dt_reason = _chosen_step(model, motion, t_end, method, rho_inf, output_interval)
    _check_run_size("simulate_prescribed", t_end, dt, output_interval, method, nu, False, dt_reason)

    start = time.perf_counter()
    info: dict = {
        "formulation": "prescribed",
        "method": method,
        "motion_stiffness": bool(motion_stiffness),
        "theory": "present" if motion_stiffness else "conventional",
        "n_modes": nu,
        "damping_ratio": zeta.tolist(),
        "path": path,
    }
    if dt_reason is not None:
        info["dt_reason"] = dt_reason
    system_terms = partial(_prescribed_system_terms, terms, motion, modal_force)
    if method == "generalized-alpha":
        times = time_grid(t_end, dt)
        info.update(dt=float(times[1] - times[0]), rho_inf=float(rho_inf))
        info.update(n_steps=times.shape[0] - 1, n_rhs_evaluations=times.shape[0])
        idx = _subsample(times.shape[0], _output_stride(output_interval, info["dt"]))
        q, qd, qdd = generalized_alpha(
            system_terms,
            times,
            q_init,
            qd_init,
            rho_inf,
            keep=idx,
            path=path,
            kernel=kernel,
            report=info,
        )
        times = times[idx]
        info["integration_s"] = time.perf_counter() - start
        energy, hub_f, hub_t = _prescribed_outputs(terms, motion, modal_force, times, q, qd, qdd)
    else:
        spacing = output_interval if output_interval is not None else dt
        times = time_grid(t_end, spacing)
        y0 = np.concatenate([q_init, qd_init, np.zeros(3)])
        rate = partial(_prescribed_rate, terms, motion, modal_force)
        y, nfev = solve_ivp_reference(rate, t_end, y0, times, method=method, rtol=rtol, atol=atol)
        q, qd = y[:, :nu], y[:, nu : 2 * nu]
        _warn_loose_tolerances(method, rtol, atol, q)
        g_all, k_all, r_all = eqs.modal_system_matrices(system_terms(times))
        qdd = r_all - np.einsum("nij,nj->ni", g_all, qd) - np.einsum("nij,nj->ni", k_all, q)
        info.update(dt=None, output_dt=float(times[1] - times[0]), rtol=rtol, atol=atol)
        info.update(n_steps=times.shape[0] - 1, n_rhs_evaluations=nfev)
        info["integration_s"] = time.perf_counter() - start
        work = {"work_hub": y[:, 2 * nu], "work_applied": y[:, 2 * nu + 1]}
        work["dissipated"] = y[:, 2 * nu + 2]
        energy, hub_f, hub_t = _prescribed_outputs(
            terms, motion, modal_force, times, q, qd, qdd, work=work
        )
    info["wall_time_s"] = time.perf_counter() - start
    info["outputs_s"] = info["wall_time_s"] - info["integration_s"]
    return SimulationResult(
        t=times, q=q, qdot=qd, hub_force=hub_f, hub_torque=hub_t, energy=energy, info=info
    )


def _modal_forces_at(modal_force, nu: int, times: np.ndarray) -> np.ndarray | None:
    """``modal_force`` at each of ``times``, (n, ν), checked; None without it."""
    if modal_force is None:
        return None
    return np.array([fm.checked_load("modal_force", modal_force, float(t), nu) for t in times])


def _prescribed_system_terms(
    terms: eqs.BodyTerms, motion, modal_force, times: np.ndarray
) -> eqs.ModalSystemTerms:
    """The prescribed-motion modal system ``q̈ + G q̇ + K q = r`` at ``times`` (n,)."""
    forces = _modal_forces_at(modal_force, terms.n_modes, times)
    return eqs.prescribed_modal_system_terms(terms, frame_history(motion, times), forces)


def _prescribed_rate(terms: eqs.BodyTerms, motion, modal_force, t: float, y: np.ndarray):
    """``ẏ`` of ``y = (q, q̇, W_hub, W_applied, E_dissipated)`` at t (the adaptive methods)."""
    nu = terms.n_modes
    qq, qv = y[:nu], y[nu : 2 * nu]
    state = motion.state(t)
    fq = fm.checked_load("modal_force", modal_force, t, nu)
    g, k, r = eqs.prescribed_modal_system(terms, state, fq)
    qa = r - g @ qv - k @ qq
    hf, ht = eqs.hub_loads(terms, state, qq, qv, qa)
    p_hub = hf @ state.velocity + ht @ state.angular_velocity
    p_app = 0.0 if fq is None else float(fq @ qv)
    p_damp = float(qv @ (terms.damping * qv))
    return np.concatenate([qv, qa, [p_hub, p_app, p_damp]])


def _prescribed_outputs(terms, motion, modal_force, times, q, qd, qdd, *, work=None):
    """Energy and momentum bookkeeping and hub loads of a prescribed-motion history.

    All samples at once.  ``work`` (``work_hub``, ``work_applied``, ``dissipated``,
    integrated with the state by the adaptive methods) replaces the trapezoidal
    sums over the samples.

    Returns
    -------
    energy : dict of str to (nt,) arrays
    hub_force, hub_torque : (nt, 3)
    """
    hist = frame_history(motion, times)
    hub_f, hub_t, kinetic, lin, ang = eqs.frame_outputs_batch(terms, hist, q, qd, qdd)
    if work is None:
        p_hub = np.einsum("na,na->n", hub_f, hist.velocity) + np.einsum(
            "na,na->n", hub_t, hist.angular_velocity
        )
        p_app = np.zeros(times.shape[0])
        forces = _modal_forces_at(modal_force, terms.n_modes, times)
        if forces is not None:
            p_app = np.einsum("ni,ni->n", forces, qd)
        p_damp = np.sum(terms.damping * qd * qd, axis=1)
        work = {
            "work_hub": _cumulative_trapezoid(times, p_hub),
            "work_applied": _cumulative_trapezoid(times, p_app),
            "dissipated": _cumulative_trapezoid(times, p_damp),
        }
    energy = {
        "kinetic": kinetic,
        "strain": 0.5 * np.sum(terms.stiffness * q * q, axis=1),
        "work_hub": work["work_hub"],
        "work_applied": work["work_applied"],
        "dissipated": work["dissipated"],
    }
    energy["work"] = energy["work_hub"] + energy["work_applied"]
    total = energy["kinetic"] + energy["strain"]
    energy["balance"] = total + energy["dissipated"] - energy["work"] - total[0]
    _momentum_entries(energy, "linear_momentum_B", lin)
    _momentum_entries(energy, "angular_momentum_B", ang)
    return energy, hub_f, hub_t


# ------------------------------------------------------------------ free
def _parse_axes(prescribed_axes) -> tuple[int, ...]:
    if prescribed_axes is None:
        return ()
    if isinstance(prescribed_axes, str | int):
        prescribed_axes = (prescribed_axes,)
    axes = []
    for ax in prescribed_axes:
        if isinstance(ax, str):
            if ax not in RIGID_SPEED_NAMES:
                raise SceneError(
                    f"prescribed axis {ax!r} unknown; use {list(RIGID_SPEED_NAMES)} or 0..5"
                )
            axes.append(RIGID_SPEED_NAMES.index(ax))
        elif isinstance(ax, int | np.integer) and 0 <= int(ax) <= 5:
            axes.append(int(ax))
        else:
            raise SceneError(f"prescribed axis {ax!r} must be 0..5 or one of {RIGID_SPEED_NAMES}")
    if len(set(axes)) != len(axes):
        raise SceneError(f"prescribed_axes lists an axis twice: {list(prescribed_axes)}")
    return tuple(sorted(axes))


def simulate_free(
    model: FlexibleBodyModel,
    t_end: float,
    *,
    initial_speeds,
    motion_stiffness: bool = True,
    method: str = "implicit-midpoint",
    dt: float | None = None,
    external_force: Callable[[float], np.ndarray] | None = None,
    external_torque: Callable[[float], np.ndarray] | None = None,
    modal_force: Callable[[float], np.ndarray] | None = None,
    prescribed_axes: Sequence[int | str] = (),
    prescribed_motion=None,
    loads: Sequence = (),
    initial_attitude=(1.0, 0.0, 0.0, 0.0),
    initial_position=(0.0, 0.0, 0.0),
    q0=None,
    qdot0=None,
    damping_ratio=0.0,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    output_interval: float | None = None,
    path: str = "fast",
    kernel: str = "auto",
) -> SimulationResult:
    """Motion of the body with B's speeds unknown (all or some of them).

    Parameters
    ----------
    model : FlexibleBodyModel
    t_end : float
        End time [time], > 0.
    initial_speeds : (6,) or (6+ν,)
        ``(v, ω)`` at t = 0 in B components [length/time, rad/time], optionally
        followed by the initial modal speeds (then ``qdot0`` must be None).
    motion_stiffness : bool
        Present (True) or conventional (False) theory.
    method : str
        ``"implicit-midpoint"`` (fixed step, Newton) or a scipy method.
    dt : float or None
        Fixed step, or output spacing for scipy methods [time]; default:
        :func:`~flexbody.dynamics.step_limit.choose_time_step` for B's initial rates
        held (``info["dt_reason"]``; give ``dt`` where B's rate grows).
    external_force, external_torque : callable ``t -> (3,)`` or None
        Resultant external force on the body and torque about O, B components.
    modal_force : callable ``t -> (ν,)`` or None
        External modal forces.
    prescribed_axes : sequence of int (0..5) or names
        Rigid speeds that are *prescribed* instead of free: ``"v1","v2","v3"``
        (B components of v^O) and ``"w1","w2","w3"`` (of ω).  For example
        ``("v1", "v2", "v3")`` pins O, and ``("v1", "v2", "v3", "w3")`` is a
        motor driving the spin about b3 while the body is free to wobble.  The
        support then applies the constraint force/torque components along
        these axes only (returned as ``hub_force``/``hub_torque``).
    prescribed_motion : object with ``state(t) -> FrameState`` or None
        Values and rates of the prescribed speeds; None holds them at their
        initial values.
    loads : sequence of HubLoad
        Loads on a rigid hub attached to B (:mod:`flexbody.dynamics.hub`): pulses and
        tables, components in B's or N's axes (those in N's axes need ``path="fast"``
        or an adaptive method, which carry the attitude).
    initial_attitude : (4,)
        Quaternion of B in N, scalar first (normalized).
    initial_position : (3,)
        Position of O in N.
    q0, qdot0 : (ν,) or None
        Initial modal coordinates and speeds.
    damping_ratio : float or (ν,)
    rtol, atol : float
        Tolerances of the scipy methods.
    output_interval : float or None
        Spacing of stored output.
    path : str
        The implicit-midpoint loop: ``"fast"``
        (:func:`~flexbody.dynamics.free_motion.integrate_midpoint_fast`: the equations
        in polynomial form, :mod:`flexbody.dynamics.free_polynomial`, with their
        analytic Jacobian — above the tables' size limit the batched equations and
        finite differences —, one LU reused across steps, the attitude carried
        along; work, dissipation and impulses integrated afterwards from the
        midpoint states) or ``"reference"`` (simplified Newton with a
        finite-difference Jacobian, the work integrated with the state; no hub loads
        in N's axes).  Both converge each step to the same tolerance (agreement
        tested).  The adaptive methods have one path.  The steps are those of
        :mod:`flexbody.dynamics.free_motion`.
    kernel : str
        Loop of the fast path: ``"auto"`` (compiled with numba where it is
        installed and pays, :mod:`flexbody.dynamics.free_kernel`), ``"numba"``
        (required) or ``"numpy"`` (``"c"`` is refused: the C loop is the
        prescribed-motion one).  ``info["kernel"]`` says which ran.

    Returns
    -------
    SimulationResult
        With ``speeds``, ``speed_rates``, ``attitude``, ``position`` set; ``energy``
        also holds ``impulse_N1..3`` and ``angular_impulse_N1..3`` (of every load on
        the body, applied and support, since t = 0: the momentum balances).

    Raises
    ------
    SceneError
        On invalid input.
    """
    _check_model(model)
    t_end = _check_positive("t_end", t_end)
    dt = _check_positive("dt", dt, allow_none=True)
    output_interval = _check_positive("output_interval", output_interval, allow_none=True)
    method = _check_method(method, FREE_METHODS)
    path = _check_path(path)
    rtol = _check_positive("rtol", rtol)
    atol = _check_positive("atol", atol)
    nu = model.n_modes
    zeta = _check_damping(damping_ratio, nu)
    u0 = _initial_speeds(initial_speeds, qdot0, nu)
    q_init = _check_vector("q0", q0, nu)
    att0 = _check_vector("initial_attitude", initial_attitude, 4)
    if np.linalg.norm(att0) == 0:
        raise SceneError("initial_attitude must be a non-zero quaternion")
    att0 = att0 / np.linalg.norm(att0)
    pos0 = _check_vector("initial_position", initial_position, 3)
    axes = _parse_axes(prescribed_axes)
    if prescribed_motion is not None and not callable(getattr(prescribed_motion, "state", None)):
        raise SceneError("prescribed_motion must have a state(t) method returning a FrameState")
    kernel = _check_free_kernel(kernel)
    problem = fm.FreeMotionProblem(
        terms=eqs.body_terms(model, motion_stiffness=motion_stiffness, damping_ratio=zeta),
        axes=axes,
        held=u0[list(axes)].copy(),
        prescribed_motion=prescribed_motion,
        external_force=external_force,
        external_torque=external_torque,
        modal_force=modal_force,
        loads=tuple(loads),
    )
    if problem.has_inertial_loads and method == "implicit-midpoint" and path == "reference":
        raise SceneError(
            "hub loads in N's axes need the attitude of B in the step: use path='fast' or an "
            "adaptive method (the reference path integrates the speeds alone)"
        )
    if prescribed_motion is not None and axes:
        u0[list(axes)] = fm.prescribed_speeds(problem, 0.0)[0]
    dt_reason = None
    if dt is None:  # the policy sees the initial rates (with the prescribed ones set)
        initial = ConstantRates(velocity=u0[0:3], angular_velocity=u0[3:6])
        dt, dt_reason = _chosen_step(model, initial, t_end, method, 1.0, output_interval)
    _check_run_size("simulate_free", t_end, dt, output_interval, method, nu, True, dt_reason)
    z0 = np.concatenate([q_init, u0, np.zeros(3)])
    info: dict = {
        "formulation": "free",
        "method": method,
        "motion_stiffness": bool(motion_stiffness),
        "theory": "present" if motion_stiffness else "conventional",
        "n_modes": nu,
        "damping_ratio": zeta.tolist(),
        "prescribed_axes": [RIGID_SPEED_NAMES[i] for i in axes],
    }
    if dt_reason is not None:
        info["dt_reason"] = dt_reason
    start = time.perf_counter()
    info["path"] = path
    if method == "implicit-midpoint":
        times = time_grid(t_end, dt)
        y, impulses, nfev, info["n_jacobians"], details = fm.midpoint_history(
            problem, times, z0, att0, pos0, path=path, kernel=kernel
        )
        info.update(details)
        idx = _subsample(times.shape[0], _output_stride(output_interval, times[1] - times[0]))
        info.update(dt=float(times[1] - times[0]), n_steps=times.shape[0] - 1)
        info["attitude_update"] = fm.MIDPOINT_ATTITUDE_UPDATE
        info["integration_s"] = time.perf_counter() - start
        fields = fm.free_outputs(problem, times[idx], y[idx], impulses[idx])
    else:
        spacing = output_interval if output_interval is not None else dt
        times = time_grid(t_end, spacing)
        y0 = np.concatenate([pos0, att0, z0])
        y, nfev = fm.integrate_adaptive(
            problem, t_end, y0, times, method=method, rtol=rtol, atol=atol
        )
        info.update(dt=None, output_dt=float(times[1] - times[0]), rtol=rtol, atol=atol)
        info.update(n_steps=times.shape[0] - 1)
        info["integration_s"] = time.perf_counter() - start
        fields = fm.free_outputs(problem, times, y, fm.sample_impulses(problem, times, y))
        _warn_loose_tolerances(method, rtol, atol, np.asarray(fields["q"]))
    info["n_rhs_evaluations"] = nfev
    info["wall_time_s"] = time.perf_counter() - start
    info["outputs_s"] = info["wall_time_s"] - info["integration_s"]
    return SimulationResult(info=info, **fields)


#: Local error (relative, and absolute against the largest modal coordinate) above which
#: an adaptive run is said to be loosely integrated: local errors accumulate over the
#: run's steps, so a 1e-4 local tolerance can leave percent-level errors.
LOOSE_TOLERANCE = 1e-4


def _warn_loose_tolerances(method: str, rtol: float, atol: float, q: np.ndarray) -> None:
    """Say so when an adaptive method's ``rtol``/``atol`` let its errors reach the response.

    ``atol`` is judged against the largest |q| of the run (its own scale), ``rtol`` as is;
    either above :data:`LOOSE_TOLERANCE` is a warning (the run still returns)."""
    scale = float(np.nanmax(np.abs(q))) if q.size else 0.0
    loose = []
    if rtol > LOOSE_TOLERANCE:
        loose.append(f"rtol {rtol:g}")
    if np.isfinite(scale) and scale > 0 and atol > LOOSE_TOLERANCE * scale:
        loose.append(f"atol {atol:g} = {atol / scale:.2g} of the largest modal coordinate")
    if loose:
        warnings.warn(
            f"{method}: {' and '.join(loose)} exceed {LOOSE_TOLERANCE:g}: the adaptive "
            "solver's errors accumulate over the run and may reach percents of the response, "
            "which no verdict checks; fix: tighter tolerances (the defaults are rtol 1e-08, "
            "atol 1e-10), or generalized-alpha with the resolution-limited step",
            stacklevel=3,
        )


def _check_free_kernel(kernel: str) -> str:
    if kernel not in KERNELS:
        raise SceneError(f"kernel must be one of {', '.join(KERNELS)}; got {kernel!r}")
    if kernel == "c":
        raise SceneError(
            "kernel='c' is the prescribed-motion step loop; a free scene's loop is compiled "
            "with numba: use kernel='auto', 'numba' or 'numpy'"
        )
    return kernel


def _initial_speeds(initial_speeds, qdot0, nu: int) -> np.ndarray:
    """``u(0) = (v, ω, q̇)`` from ``initial_speeds`` (6 or 6+ν entries) and ``qdot0``."""
    u_in = np.asarray(initial_speeds, dtype=float).reshape(-1)
    if u_in.shape == (6 + nu,):
        if qdot0 is not None:
            raise SceneError("initial_speeds includes modal speeds; do not also give qdot0")
        u0 = u_in.copy()
    elif u_in.shape == (6,):
        u0 = np.concatenate([u_in, _check_vector("qdot0", qdot0, nu)])
    else:
        raise SceneError(
            f"initial_speeds must have 6 (v, ω) or {6 + nu} entries, got {u_in.shape[0]}"
        )
    if not np.all(np.isfinite(u0)):
        raise SceneError("initial_speeds contains NaN or Inf")
    return u0
