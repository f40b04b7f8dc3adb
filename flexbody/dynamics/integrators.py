"""Time integrators: one entry per scheme, its fast paths behind it.

* :func:`generalized_alpha` — fixed-step Chung–Hulbert generalized-α for
  ``q̈ + G(t) q̇ + K(t) q = r(t)`` (the prescribed-motion modal system, its
  matrices given as combinations of constant matrices,
  :class:`~flexbody.dynamics.equations.ModalSystemTerms`): second-order accurate,
  high frequencies damped to the spectral radius ``rho_inf``.  ``path="fast"``
  (default) runs the whole step loop compiled (:mod:`flexbody.dynamics.step_kernel`):
  in C where the extension ``flexbody.dynamics._compiled_loops`` was built at install
  time — always, since it loads in about a millisecond — else with numba where it is
  installed and pays its 0.4 s start-up (:data:`COMPILED_MIN_WORK`), else on numpy with
  every step's matrices built in batch and the step written as an affine map of
  ``(q, q̇, q̈)`` (stacked LAPACK solves, then a tight loop); ``kernel=`` chooses
  between them.
  ``path="reference"`` builds and solves one step at a time.
* :func:`implicit_midpoint` — the fixed-step implicit midpoint rule for a
  nonlinear first-order system ``ẏ = f(t, y)`` (the free-motion equations),
  solved by Newton's method.  It is symplectic and conserves every quadratic
  invariant (here: the quaternion norm, and for a rigid body the kinetic energy
  and ``|H|``) to the Newton tolerance.  ``path="fast"`` uses a supplied
  (analytic or vectorized) Jacobian, one LU factorization reused across steps and
  an extrapolated start; ``path="reference"`` simplified Newton with a
  finite-difference Jacobian.  Both converge each step to the same tolerance.
* :func:`solve_ivp_reference` — scipy's adaptive solvers (RK45, DOP853,
  Radau, BDF, LSODA).
* :func:`cayley_attitude`, :func:`cayley_position` — the attitude and position
  of B in N that go with the implicit midpoint rule.

All functions are pure: they take callables and arrays and return arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass
from functools import partial

import numpy as np

from flexbody.core.errors import SceneError

from .equations import ModalSystemTerms, modal_system_matrices
from .step_kernel import (
    DISABLE_COMPILED_ENV,
    DISABLE_ENV,
    c_steps,
    compiled_is_warm,
    disable_compiled,
    interrupts_held,
    mark_warm,
    numba_steps,
)

__all__ = [
    "SCIPY_METHODS",
    "PATHS",
    "KERNELS",
    "KernelUnavailableError",
    "GeneralizedAlphaParameters",
    "generalized_alpha_parameters",
    "generalized_alpha",
    "COMPILED_MIN_WORK",
    "AFFINE_MAX_MODES",
    "implicit_midpoint",
    "cayley_attitude",
    "cayley_position",
    "solve_ivp_reference",
    "time_grid",
]

#: Method names accepted by :func:`solve_ivp_reference`.
SCIPY_METHODS = ("RK45", "DOP853", "Radau", "BDF", "LSODA")
#: Code paths of the fixed-step schemes: ``fast`` (default) and ``reference`` (step by step).
PATHS = ("fast", "reference")
#: Step loops of the fast generalized-α path: ``auto`` (C where built, else numba where it
#: pays, else numpy), ``c``, ``numba``, ``numpy``.
KERNELS = ("auto", "c", "numba", "numpy")


class KernelUnavailableError(SceneError, RuntimeError):
    """A step loop was required (``kernel="c"`` or ``"numba"``) that is not available here.

    A :class:`~flexbody.core.errors.SceneError` (the command prints its message) and a
    RuntimeError (what :func:`generalized_alpha` documents).
    """


@dataclass(frozen=True)
class GeneralizedAlphaParameters:
    """Chung–Hulbert parameters (J. Appl. Mech. 60, 1993)."""

    alpha_m: float
    alpha_f: float
    gamma: float
    beta: float


def generalized_alpha_parameters(rho_inf: float) -> GeneralizedAlphaParameters:
    """Parameters giving spectral radius ``rho_inf`` at infinite frequency.

    ``α_m = (2ρ∞ − 1)/(ρ∞ + 1)``, ``α_f = ρ∞/(ρ∞ + 1)``,
    ``γ = ½ − α_m + α_f``, ``β = ¼ (1 − α_m + α_f)²``.

    Parameters
    ----------
    rho_inf : float
        In [0, 1]; 1 is the (non-dissipative) trapezoidal rule.
    """
    if not (0.0 <= rho_inf <= 1.0):
        raise ValueError(f"rho_inf must lie in [0, 1], got {rho_inf!r}")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return GeneralizedAlphaParameters(am, af, gamma, beta)


def time_grid(t_end: float, dt: float) -> np.ndarray:
    """Uniform grid ``0, h, …, t_end`` with ``h ≤ dt`` dividing ``t_end`` exactly."""
    n = max(1, int(np.ceil(t_end / dt - 1e-9)))
    return np.linspace(0.0, t_end, n + 1)


def generalized_alpha(
    system_terms: Callable[[np.ndarray], ModalSystemTerms],
    times: np.ndarray,
    q0: np.ndarray,
    qdot0: np.ndarray,
    rho_inf: float = 0.9,
    *,
    keep: np.ndarray | None = None,
    path: str = "fast",
    kernel: str = "auto",
    report: dict | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Generalized-α (Chung–Hulbert) for ``q̈ + G(t) q̇ + K(t) q = r(t)``.

    The balance is enforced at ``t_{n+1−α_f}`` with accelerations at
    ``t_{n+1−α_m}``: ``a_{n+1−α_m} + G v_{n+1−α_f} + K d_{n+1−α_f} = r``
    (matrices and ``r`` evaluated at ``t_{n+1−α_f}``), and Newmark updates;
    the parameters are :func:`generalized_alpha_parameters`.

    Parameters
    ----------
    system_terms : callable ``t (n,) -> ModalSystemTerms``
        ``G_n = G₀ + Σ_p g_coef[n, p] g_basis[p]``, ``K_n`` likewise and ``r_n``
        at the n times (:func:`~flexbody.dynamics.equations.prescribed_modal_system_terms`).
    times : (nt,) array
        Step times (any spacing), starting at the initial time [time].
    q0, qdot0 : (ν,) arrays
        Initial displacement and velocity.
    rho_inf : float
        Spectral radius at infinite frequency, in [0, 1].
    keep : (m,) int array or None
        Indices of ``times`` whose states are returned (default all).
    path : str
        ``"fast"``: the step loop of ``kernel``, matrices built in batch;
        ``"reference"``: one step at a time (``system_terms`` at each balance time,
        one ν × ν solve).  Same scheme, same answers to round-off (tested).
    kernel : str
        Step loop of the fast path: ``"auto"`` — the C loop where it was built (always:
        it costs nothing to load), else the numba kernel when numba is available and
        either warm in this process already or the run is long enough to pay its
        start-up (``n_steps · max(ν, 8)² ≥`` :data:`COMPILED_MIN_WORK`), else numpy;
        ``"c"`` (RuntimeError if the C module is missing); ``"numba"`` (RuntimeError if
        numba is missing); ``"numpy"`` — the affine step maps up to
        :data:`AFFINE_MAX_MODES` modes, above that one solve per step with the
        batch-built matrices.
    report : dict or None
        Receives ``"kernel"`` (``"c"``, ``"numba"`` or ``"numpy"``: what ran) on the fast
        path.

    Returns
    -------
    q, qdot, qddot : (m, ν) arrays
        At ``times[keep]``.

    Raises
    ------
    ValueError
        Unknown ``path`` or ``kernel``.
    KernelUnavailableError
        (a RuntimeError) ``kernel="c"`` without the C module, ``kernel="numba"`` without
        numba.
    numpy.linalg.LinAlgError
        A singular step matrix (naming its time).
    """
    if path not in PATHS:
        raise ValueError(f"path must be one of {PATHS}, got {path!r}")
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {KERNELS}, got {kernel!r}")
    times = np.asarray(times, dtype=float)
    if path == "reference":
        q, v, a = _generalized_alpha_per_step(system_terms, times, q0, qdot0, rho_inf)
        if keep is None:
            return q, v, a
        return q[keep], v[keep], a[keep]
    return _generalized_alpha_combined(
        system_terms, times, q0, qdot0, rho_inf, keep=keep, kernel=kernel, report=report
    )


def _one_step_system(system_terms, t: float):
    """``(U, G, K, r)`` at the single time t from the batched ``system_terms``."""
    g, k, r = modal_system_matrices(system_terms(np.array([t])))
    return np.eye(r.shape[1]), g[0], k[0], r[0]


def _generalized_alpha_per_step(
    system_terms: Callable[[np.ndarray], ModalSystemTerms],
    times: np.ndarray,
    q0: np.ndarray,
    qdot0: np.ndarray,
    rho_inf: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference path of :func:`generalized_alpha`: all states, (nt, ν) each."""
    par = generalized_alpha_parameters(rho_inf)
    am, af, gamma, beta = par.alpha_m, par.alpha_f, par.gamma, par.beta
    nt = times.shape[0]
    nu = q0.shape[0]
    q = np.empty((nt, nu))
    v = np.empty((nt, nu))
    a = np.empty((nt, nu))
    q[0], v[0] = q0, qdot0
    m0, g0, k0, r0 = _one_step_system(system_terms, float(times[0]))
    a[0] = np.linalg.solve(m0, r0 - g0 @ qdot0 - k0 @ q0)
    for n in range(nt - 1):
        h = float(times[n + 1] - times[n])
        tf = float(times[n + 1] - af * h)
        m, g, k, r = _one_step_system(system_terms, tf)
        # predictors (a_{n+1} = 0)
        qp = q[n] + h * v[n] + h * h * (0.5 - beta) * a[n]
        vp = v[n] + h * (1.0 - gamma) * a[n]
        q_f = (1.0 - af) * qp + af * q[n]
        v_f = (1.0 - af) * vp + af * v[n]
        lhs = (1.0 - am) * m + (1.0 - af) * (gamma * h * g + beta * h * h * k)
        rhs = r - am * (m @ a[n]) - g @ v_f - k @ q_f
        a[n + 1] = np.linalg.solve(lhs, rhs)
        q[n + 1] = qp + beta * h * h * a[n + 1]
        v[n + 1] = vp + gamma * h * a[n + 1]
    return q, v, a


#: Up to this many modes the numpy path of :func:`generalized_alpha` forms each step's
#: (3ν × 3ν) affine map; above it the loop solves each step's ν × ν system
#: with the batch-built matrices (measured crossover: benchmarks/dynamics_speed.py).
AFFINE_MAX_MODES = 16
#: Memory per chunk of batch-built step matrices: larger chunks amortize the stacked
#: inverse of the affine loop; the per-step loop keeps its matrices nearer the cache.
_CHUNK_BYTES = 4 * 2**20
_AFFINE_CHUNK_BYTES = 16 * 2**20


def _generalized_alpha_affine(
    system_batch: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]],
    times: np.ndarray,
    q0: np.ndarray,
    qdot0: np.ndarray,
    rho_inf: float = 0.9,
    *,
    keep: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The numpy fast path of :func:`generalized_alpha`: all steps built in batch.

    The same scheme as the per-step reference path, written
    as an affine map of the state ``x_n = (q_n, q̇_n, q̈_n)``::

        x_{n+1} = Φ_n x_n + c_n,

    ``Φ_n``, ``c_n`` from one stacked LAPACK solve per chunk of steps
    (``L_n [X_n | y_n] = [−C_n | r_n]`` with ``L_n = (1−α_m) U + (1−α_f)(γ h G_n
    + β h² K_n)`` and the coupling ``C_n = [K_n, G_n + (1−α_f) h K_n, α_m U +
    (1−α_f) h (1−γ) G_n + (1−α_f) h² (½−β) K_n]``; derivation in
    ``docs/performance.md``), then applied in a tight loop
    (ν ≤ :data:`AFFINE_MAX_MODES`).  With more modes forming Φ costs more
    than solving, so the loop solves ``L_n a_{n+1} = r_n − C_n x_n``
    with the batch-built ``L_n``, ``G_n``, ``K_n``, ``r_n``.  Matrices are built
    in chunks of steps (memory stays bounded for any step count).

    Parameters
    ----------
    system_batch : callable ``t (n,) -> (G (n, ν, ν), K (n, ν, ν), r (n, ν))``
        The system at many times (M = U).
    times : (nt,) array
        Step times (any spacing), starting at the initial time.
    q0, qdot0 : (ν,) arrays
    rho_inf : float
    keep : (m,) int array or None
        Indices of ``times`` whose states are returned (default all).

    Returns
    -------
    q, qdot, qddot : (m, ν) arrays
        At ``times[keep]``.
    """
    par = generalized_alpha_parameters(rho_inf)
    times = np.asarray(times, dtype=float)
    nt = times.shape[0]
    nu = q0.shape[0]
    keep = np.arange(nt) if keep is None else np.asarray(keep, dtype=int)
    out = np.empty((keep.shape[0], 3 * nu))
    g0, k0, r0 = system_batch(times[:1])
    x = np.concatenate([q0, qdot0, r0[0] - g0[0] @ qdot0 - k0[0] @ q0])
    slot = np.full(nt, -1)
    slot[keep] = np.arange(keep.shape[0])
    if slot[0] >= 0:
        out[slot[0]] = x
    steps = np.diff(times)
    t_f = times[1:] - par.alpha_f * steps
    affine = nu <= AFFINE_MAX_MODES
    per_step = 8 * (nu * nu * (13 if affine else 5) + 4 * nu)
    chunk = max(16, (_AFFINE_CHUNK_BYTES if affine else _CHUNK_BYTES) // per_step)
    beta_h2 = par.beta * steps * steps
    gamma_h = par.gamma * steps
    # predictor parts of the map: q + h v + h²(½−β) a ; v + h(1−γ) a
    for start in range(0, nt - 1, chunk):
        stop = min(nt - 1, start + chunk)
        h = steps[start:stop]
        g, k, r = system_batch(t_f[start:stop])
        if affine:
            m = stop - start
            d = 3 * nu
            am, af = par.alpha_m, par.alpha_f
            hh = h[:, None, None]
            lhs = (1.0 - af) * par.gamma * hh * g
            lhs += ((1.0 - af) * par.beta) * (hh * hh) * k
            lhs[:, range(nu), range(nu)] += 1.0 - am
            # right-hand sides [−K, −(G + (1−α_f)h K), −(α_m U + (1−α_f)h(1−γ) G
            # + (1−α_f)h²(½−β) K), r]: the coupling of a_{n+1} to x_n, in one buffer
            rhs = np.empty((m, nu, d + 1))
            np.negative(k, out=rhs[:, :, 0:nu])
            blk = rhs[:, :, nu : 2 * nu]
            np.multiply(-(1.0 - af) * hh, k, out=blk)
            blk -= g
            blk = rhs[:, :, 2 * nu : d]
            np.multiply(-(1.0 - af) * (0.5 - par.beta) * hh * hh, k, out=blk)
            blk -= (1.0 - af) * (1.0 - par.gamma) * hh * g
            blk[:, range(nu), range(nu)] -= am
            rhs[:, :, d] = r
            # (m, ν, 3ν+1): a_{n+1} = X x_n + y.  L⁻¹ once per step, then one product:
            # half the time of a stacked solve with 3ν + 1 right-hand sides, and L is
            # well conditioned ((1−α_m) U plus O(h) and O(h² ω²) terms)
            sol = np.matmul(np.linalg.inv(lhs), rhs)
            # augmented maps [[Φ, c], [0, 1]] acting on (x, 1): Φ = P + e ⊗ X with the
            # predictor P = [[U, hU, h²(½−β)U], [0, U, h(1−γ)U], [0, 0, 0]], e = (βh², γh, 1)
            phi = np.empty((m, d + 1, d + 1))
            np.multiply(beta_h2[start:stop, None, None], sol, out=phi[:, 0:nu, :])
            np.multiply(gamma_h[start:stop, None, None], sol, out=phi[:, nu : 2 * nu, :])
            phi[:, 2 * nu : d, :] = sol
            phi[:, d, :] = 0.0
            phi[:, d, d] = 1.0
            diag = np.arange(nu)
            phi[:, diag, diag] += 1.0
            phi[:, diag, nu + diag] += h[:, None]
            phi[:, diag, 2 * nu + diag] += (h * h * (0.5 - par.beta))[:, None]
            phi[:, nu + diag, nu + diag] += 1.0
            phi[:, nu + diag, 2 * nu + diag] += (h * (1.0 - par.gamma))[:, None]
            xa = np.append(x, 1.0)
            states = []
            for step_map in list(phi):  # the tight loop: one small matvec per step
                xa = step_map.dot(xa)
                states.append(xa)
            block = np.array(states)[:, :d]
            x = block[-1].copy()
            rows = slot[start + 1 : stop + 1]
            mine = rows >= 0
            out[rows[mine]] = block[mine]
        else:
            from scipy.linalg.lapack import dgesv

            am, af = par.alpha_m, par.alpha_f
            hh = h[:, None, None]
            lhs = (1.0 - af) * (par.gamma * hh * g + par.beta * hh * hh * k)
            lhs += (1.0 - am) * np.eye(nu)
            c_q = h * h * (0.5 - par.beta)
            c_v = h * (1.0 - par.gamma)
            for j in range(stop - start):
                n = start + j
                q, v, a = x[:nu], x[nu : 2 * nu], x[2 * nu :]
                # r − K q_f − G v_f − α_m a  with the predictors at t_{n+1−α_f}
                q_f = q + (1.0 - af) * (h[j] * v + c_q[j] * a)
                v_f = v + (1.0 - af) * c_v[j] * a
                _, _, a_new, fail = dgesv(lhs[j], r[j] - k[j] @ q_f - g[j] @ v_f - am * a)
                if fail != 0:
                    raise np.linalg.LinAlgError(
                        f"generalized-α: singular step matrix at t = {times[n]:.6g}"
                    )
                x = np.concatenate(
                    [
                        q + h[j] * v + c_q[j] * a + beta_h2[n] * a_new,
                        v + c_v[j] * a + gamma_h[n] * a_new,
                        a_new,
                    ]
                )
                if slot[n + 1] >= 0:
                    out[slot[n + 1]] = x
    return out[:, 0:nu], out[:, nu : 2 * nu], out[:, 2 * nu :]


#: Steps per call of the compiled kernel (its coefficient tables: ~(pg + pk + ν) · 8 B a step).
_KERNEL_CHUNK = 2**16
#: ``n_steps · max(ν, 8)²`` from which :func:`generalized_alpha` (kernel "auto") uses the numba
#: kernel by default although numba is not warm in the process (and the C loop is not built:
#: that one always runs): numba's one-time cost (~0.4 s a process,
#: :mod:`flexbody.dynamics.step_kernel`) is about what the numpy path spends on 65 000 steps of
#: 8 modes (~6 µs a step, benchmarks/dynamics_speed.py).
COMPILED_MIN_WORK = 2**22


def _unavailable(kernel: str) -> KernelUnavailableError:
    if kernel == "c":
        fix = (
            "the extension flexbody.dynamics._compiled_loops is not built or "
            f"{DISABLE_COMPILED_ENV} is set: `pip install -e .` with a C compiler (gcc) "
            "builds it"
        )
    else:
        fix = f"numba is not available here or {DISABLE_ENV} is set: pip install numba and unset it"
    return KernelUnavailableError(
        f"generalized_alpha(kernel={kernel!r}): the {kernel} kernel is not available ({fix})"
        " - or pass kernel='auto', which falls back to what is there"
    )


def _generalized_alpha_combined(
    system_terms: Callable[[np.ndarray], ModalSystemTerms],
    times: np.ndarray,
    q0: np.ndarray,
    qdot0: np.ndarray,
    rho_inf: float = 0.9,
    *,
    keep: np.ndarray | None = None,
    kernel: str = "auto",
    report: dict | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fast path of :func:`generalized_alpha`: a compiled loop or the numpy loop.

    With the C module or numba the whole step loop runs compiled
    (:mod:`flexbody.dynamics.step_kernel`: per step ``G_n``, ``K_n``, ``L_n`` formed from
    the coefficients and one ν × ν elimination with partial pivoting); without them,
    :func:`_generalized_alpha_affine` on the matrices built in batch.  Same answers to
    round-off (tested to 1e-10).

    Parameters
    ----------
    system_terms : callable ``t (n,) -> ModalSystemTerms``
        The system at many times.
    times : (nt,) array
        Step times (any spacing), starting at the initial time.
    q0, qdot0 : (ν,) arrays
    rho_inf : float
    keep : (m,) int array or None
        Indices of ``times`` whose states are returned (default all).
    kernel : str
        One of :data:`KERNELS`.  ``"auto"``: the C loop where it is built; else the numba
        kernel when numba is available and either warm in this process already or the run
        is long enough to pay its start-up (``n_steps · max(ν, 8)² ≥``
        :data:`COMPILED_MIN_WORK`); else numpy.  ``"c"``, ``"numba"``: require that loop
        (:class:`KernelUnavailableError` if it is missing); ``"numpy"``: numpy.
    report : dict or None
        Receives ``"kernel"``: ``"c"``, ``"numba"`` or ``"numpy"`` (what ran).

    Returns
    -------
    q, qdot, qddot : (m, ν) arrays
        At ``times[keep]``.
    """
    times = np.asarray(times, dtype=float)
    loop, function = None, None
    if kernel in ("auto", "c"):
        function = c_steps()
        loop = "c" if function is not None else None
        if kernel == "c" and function is None:
            raise _unavailable("c")
    if loop is None and kernel in ("auto", "numba"):
        work = (times.shape[0] - 1) * max(q0.shape[0], 8) ** 2
        if kernel == "numba" or compiled_is_warm() or work >= COMPILED_MIN_WORK:
            function = numba_steps()
            loop = "numba" if function is not None else None
        if kernel == "numba" and function is None:
            raise _unavailable("numba")
    if loop == "c":  # its errors are errors (bad arguments, memory): no fallback
        out = _combined_compiled(function, system_terms, times, q0, qdot0, rho_inf, keep, loop="c")
    elif loop == "numba":
        try:
            out = _combined_compiled(function, system_terms, times, q0, qdot0, rho_inf, keep)
            mark_warm()
        except _KernelFailure as failure:  # numba could not compile or load: numpy path
            if kernel == "numba":
                raise failure.__cause__ from None
            disable_compiled(str(failure))
            loop = None
    if loop is None:
        system_batch = partial(_matrices_of, system_terms)
        out = _generalized_alpha_affine(system_batch, times, q0, qdot0, rho_inf, keep=keep)
    if report is not None:
        report["kernel"] = "numpy" if loop is None else loop
    return out


def _matrices_of(system_terms, t: np.ndarray):
    """``(G, K, r)`` at the times ``t`` from the coefficient form."""
    return modal_system_matrices(system_terms(t))


class _KernelFailure(Exception):
    """The compiled kernel itself failed (numba could not compile or load it)."""


def _combined_compiled(kernel, system_terms, times, q0, qdot0, rho_inf, keep, *, loop="numba"):
    """Run ``kernel`` (:func:`~flexbody.dynamics.step_kernel.generalized_alpha_steps` or a
    compiled version) over ``times`` in chunks of :data:`_KERNEL_CHUNK` steps.

    ``loop="numba"``: the first call, which may compile, holds Ctrl-C, and any exception of
    the call is a :class:`_KernelFailure`; ``loop="c"``: the call's exceptions pass as they
    are (the C loop loads nothing and compiles nothing).
    """
    par = generalized_alpha_parameters(rho_inf)
    params = np.array([par.alpha_m, par.alpha_f, par.gamma, par.beta])
    nt = times.shape[0]
    nu = q0.shape[0]
    keep = np.arange(nt) if keep is None else np.asarray(keep, dtype=int)
    out = np.empty((keep.shape[0], 3 * nu))
    g0, k0, r0 = modal_system_matrices(system_terms(times[:1]))
    x = np.concatenate([q0, qdot0, r0[0] - g0[0] @ qdot0 - k0[0] @ q0]).astype(float)
    slot = np.full(nt, -1, dtype=np.int64)
    slot[keep] = np.arange(keep.shape[0])
    if slot[0] >= 0:
        out[slot[0]] = x
    steps = np.diff(times)
    t_f = times[1:] - par.alpha_f * steps
    for start in range(0, nt - 1, _KERNEL_CHUNK):
        stop = min(nt - 1, start + _KERNEL_CHUNK)
        sys_ = system_terms(t_f[start:stop])
        arrays = [
            np.ascontiguousarray(a, dtype=float)
            for a in (
                sys_.g_const,
                sys_.g_coef,
                sys_.g_basis,
                sys_.k_const,
                sys_.k_coef,
                sys_.k_basis,
                sys_.r,
                steps[start:stop],
            )
        ]
        rows = slot[start + 1 : stop + 1]
        if loop == "c":
            failed = kernel(*arrays, params, x, rows, out)
        else:
            try:
                # the first call compiles (or loads the cache): Ctrl-C is held until it returns
                first = start == 0 and not compiled_is_warm()
                with interrupts_held() if first else nullcontext():
                    failed = kernel(*arrays, params, x, rows, out)
            except Exception as exc:  # noqa: BLE001 - only the kernel call: numba's failures
                raise _KernelFailure(f"{type(exc).__name__}: {exc}") from exc
        if failed >= 0:
            raise np.linalg.LinAlgError(
                f"generalized-α: singular step matrix at t = {times[start + failed]:.6g}"
            )
    return out[:, 0:nu], out[:, nu : 2 * nu], out[:, 2 * nu :]


def _jacobian(fun, t: float, y: np.ndarray, f0: np.ndarray) -> np.ndarray:
    n = y.shape[0]
    jac = np.empty((n, n))
    for i in range(n):
        step = 1e-7 * max(1.0, abs(y[i]))
        yp = y.copy()
        yp[i] += step
        jac[:, i] = (fun(t, yp) - f0) / step
    return jac


def _not_converged(t: float, h: float) -> RuntimeError:
    return RuntimeError(
        f"implicit midpoint: Newton did not converge at t = {t:.6g} (step {h:.3g}); reduce dt"
    )


def implicit_midpoint(
    fun: Callable[[float, np.ndarray], np.ndarray],
    times: np.ndarray,
    y0: np.ndarray,
    *,
    jacobian: Callable[[float, np.ndarray], np.ndarray] | None = None,
    path: str = "fast",
    tol: float = 1e-12,
    max_iter: int = 12,
    reuse_iterations: int = 3,
) -> tuple[np.ndarray, int, int]:
    """Implicit midpoint rule ``y₁ = y₀ + h f(t₀ + h/2, (y₀ + y₁)/2)``.

    Newton's method on each step's increment, converged to
    ``max|Δy| ≤ tol · max(1, |y|)``.

    * ``path="fast"``: the Jacobian ``∂f/∂y`` from ``jacobian`` (analytic, or one
      vectorized evaluation of finite differences; forward differences of ``fun``
      when None) at the midpoint of the predicted step; one LU factorization
      (LAPACK ``dgetrf``/``dgetrs``) of ``U − (h/2) J`` kept across iterations and
      steps while Newton converges in at most ``reuse_iterations`` iterations
      (refreshed when it needs more; a step where the kept factorization fails is
      redone by full Newton from the predictor, the Jacobian at each iterate); the
      start of each step's iteration extrapolated from the previous steps (no
      extra ``fun`` call for a predictor).
    * ``path="reference"``: simplified Newton from the explicit Euler predictor
      with a finite-difference Jacobian (``jacobian`` is not used), kept from step
      to step and refreshed when the iteration converges slowly (more than 5
      iterations) or fails.

    Parameters
    ----------
    fun : callable ``(t, y) -> ẏ``
    times : (nt,) array
        Step times (any spacing; the fast path's extrapolation assumes near-uniform).
    y0 : (n,) array
    jacobian : callable ``(t, y) -> (n, n)`` or None
        ``∂f/∂y`` at (t, y); any accuracy that lets Newton converge (the
        converged answer does not depend on it).
    path : str
        ``"fast"`` or ``"reference"``.
    tol : float
        Newton tolerance (relative to ``max(1, |y|)``).
    max_iter : int
        Newton iterations per attempt; each step has two attempts (the second
        with a fresh Jacobian) before giving up.
    reuse_iterations : int
        Fast path: the factorization is kept for the next step while a step
        converges in at most this many iterations.

    Returns
    -------
    y : (nt, n) array
    n_evaluations : int
        Calls of ``fun`` (finite-difference Jacobians included).
    n_jacobians : int
        Jacobians formed (fast path: = LU factorizations).

    Raises
    ------
    ValueError
        Unknown ``path``.
    RuntimeError
        If Newton's method does not converge (reduce the step).
    """
    if path not in PATHS:
        raise ValueError(f"path must be one of {PATHS}, got {path!r}")
    if path == "reference":
        return _midpoint_simplified_newton(fun, times, y0, tol=tol, max_iter=max_iter)
    return _midpoint_reused_lu(
        fun, jacobian, times, y0, tol=tol, max_iter=max_iter, reuse_iterations=reuse_iterations
    )


def _midpoint_simplified_newton(
    fun: Callable[[float, np.ndarray], np.ndarray],
    times: np.ndarray,
    y0: np.ndarray,
    *,
    tol: float,
    max_iter: int,
) -> tuple[np.ndarray, int, int]:
    """The reference path of :func:`implicit_midpoint`."""
    nt = times.shape[0]
    n = y0.shape[0]
    y = np.empty((nt, n))
    y[0] = y0
    nfev = 0
    eye = np.eye(n)
    jac = None
    njev = 0
    for step in range(nt - 1):
        h = float(times[step + 1] - times[step])
        tm = float(times[step]) + 0.5 * h
        y_old = y[step]
        f0 = fun(tm, y_old)
        nfev += 1
        scale = max(1.0, float(np.max(np.abs(y_old))))
        for attempt in range(2):
            if jac is None or attempt == 1:
                jac = _jacobian(fun, tm, y_old, f0)
                nfev += n
                njev += 1
            lhs = eye - 0.5 * h * jac
            y_new = y_old + h * f0
            converged = False
            n_iter = 0
            for _ in range(max_iter):
                n_iter += 1
                res = y_new - y_old - h * fun(tm, 0.5 * (y_old + y_new))
                nfev += 1
                delta = np.linalg.solve(lhs, -res)
                y_new = y_new + delta
                if np.max(np.abs(delta)) <= tol * scale:
                    converged = True
                    break
            if converged:
                if n_iter > 5:
                    jac = None
                break
        else:
            raise _not_converged(float(times[step]), h)
        y[step + 1] = y_new
    return y, nfev, njev


def _difference_jacobian(fun, t: float, y: np.ndarray) -> np.ndarray:
    """Forward-difference ``∂f/∂y`` at (t, y) (n + 1 calls of ``fun``)."""
    return _jacobian(fun, t, y, fun(t, y))


def _factor(jacobian, eye: np.ndarray, t: float, y_mid: np.ndarray, h: float):
    """LU factors of the midpoint residual's Jacobian ``U − (h/2) ∂f/∂y`` at ``y_mid``."""
    from scipy.linalg.lapack import dgetrf

    lu, piv, info = dgetrf(eye - 0.5 * h * jacobian(t, y_mid))
    if info != 0:
        raise _not_converged(t, h)
    return lu, piv


def _midpoint_reused_lu(
    fun: Callable[[float, np.ndarray], np.ndarray],
    jacobian: Callable[[float, np.ndarray], np.ndarray] | None,
    times: np.ndarray,
    y0: np.ndarray,
    *,
    tol: float,
    max_iter: int,
    reuse_iterations: int,
) -> tuple[np.ndarray, int, int]:
    """The fast path of :func:`implicit_midpoint`."""
    from scipy.linalg.lapack import dgetrs

    nt = times.shape[0]
    n = y0.shape[0]
    y = np.empty((nt, n))
    y[0] = y0
    nfev = 0
    njev = 0
    eye = np.eye(n)
    lu = None
    lu_h = None
    # without a Jacobian: forward differences of fun (n + 1 calls, counted in nfev)
    jac_at = jacobian if jacobian is not None else partial(_difference_jacobian, fun)
    jac_calls = 0 if jacobian is not None else n + 1
    for step in range(nt - 1):
        h = float(times[step + 1] - times[step])
        tm = float(times[step]) + 0.5 * h
        y_old = y[step]
        scale = max(1.0, float(np.abs(y_old).max()))
        limit = tol * scale
        if step == 0:
            start = h * fun(tm, y_old)
            nfev += 1
        elif step == 1:
            start = y_old - y[step - 1]
        else:  # quadratic extrapolation through the last three (uniform) steps
            start = 2.0 * y_old - 3.0 * y[step - 1] + y[step - 2]
        # Newton on the increment d = y_{n+1} − y_n:  d − h f(t_m, y_n + d/2) = 0
        for attempt in range(2):
            d = start.copy()
            if lu is None or attempt == 1 or abs(h - lu_h) > 1e-9 * h:
                # the residual's Jacobian is U − (h/2) ∂f/∂y at the midpoint
                lu = _factor(jac_at, eye, tm, y_old + 0.5 * d, h)
                lu_h = h
                njev += 1
                nfev += jac_calls
            converged = False
            n_iter = 0
            for _ in range(max_iter):
                n_iter += 1
                if attempt == 1 and n_iter > 1:  # full Newton: Jacobian at each iterate
                    lu = _factor(jac_at, eye, tm, y_old + 0.5 * d, h)
                    njev += 1
                    nfev += jac_calls
                delta = dgetrs(lu[0], lu[1], h * fun(tm, y_old + 0.5 * d) - d)[0]
                nfev += 1
                d += delta
                if np.abs(delta).max() <= limit:
                    converged = True
                    break
            if converged:
                if n_iter > reuse_iterations:
                    lu = None
                break
        else:
            raise _not_converged(float(times[step]), h)
        y[step + 1] = y_old + d
    return y, nfev, njev


def cayley_attitude(
    times: np.ndarray, quaternion0: np.ndarray, angular_velocity: np.ndarray
) -> np.ndarray:
    """Attitude of B by Cayley steps with the midpoint angular velocity.

    ``C_{n+1} = C_n cay(h [ω̄×])`` with ``ω̄ = (ω_n + ω_{n+1})/2``; as a
    quaternion ``p_{n+1} = p_n ⊗ (1, h ω̄/2)/√(1 + h²|ω̄|²/4)``.  Paired with
    the implicit midpoint rule for the body-frame momenta (``ṗ = −ω × p``
    becomes ``p_{n+1} = cay(−h[ω̄×]) p_n``) the N components ``C p`` are
    conserved exactly.

    Parameters
    ----------
    times : (nt,) array
    quaternion0 : (4,) array
        Scalar first, unit.
    angular_velocity : (nt, 3) array
        ω at the step times, B components.

    Returns
    -------
    (nt, 4) array
    """
    nt = times.shape[0]
    out = np.empty((nt, 4))
    out[0] = quaternion0
    # the step rotations d_n = (1, h ω̄/2)/√(1 + h²|ω̄|²/4) for all steps at once,
    # then the product chain p_{n+1} = p_n ⊗ d_n in scalar arithmetic
    h = np.diff(np.asarray(times, dtype=float))
    half = 0.5 * h[:, None] * 0.5 * (angular_velocity[1:] + angular_velocity[:-1])
    inv = 1.0 / np.sqrt(1.0 + np.einsum("ni,ni->n", half, half))
    rot = np.column_stack([inv, half * inv[:, None]]).tolist()
    e0, e1, e2, e3 = (float(x) for x in quaternion0)
    rows = [(e0, e1, e2, e3)]
    for d0, d1, d2, d3 in rot:
        e0, e1, e2, e3 = (
            e0 * d0 - e1 * d1 - e2 * d2 - e3 * d3,
            e0 * d1 + d0 * e1 + e2 * d3 - e3 * d2,
            e0 * d2 + d0 * e2 + e3 * d1 - e1 * d3,
            e0 * d3 + d0 * e3 + e1 * d2 - e2 * d1,
        )
        rows.append((e0, e1, e2, e3))
    out[:] = rows
    return out


def cayley_position(
    times: np.ndarray,
    position0: np.ndarray,
    quaternions: np.ndarray,
    velocity: np.ndarray,
    angular_velocity: np.ndarray,
) -> np.ndarray:
    """Position of O companion to :func:`cayley_attitude`.

    ``X_{n+1} = X_n + h C_n (v̄ + (h/2) ω̄ × v̄) / (1 + h²|ω̄|²/4)`` with
    midpoint ``v̄``, ``ω̄``: with the implicit midpoint rule for the speeds of
    a rigid body this makes the angular momentum about N's origin,
    ``X × P + C π``, an exact invariant of the discrete map (with
    ``(N a) × (N b) = det N · N⁻ᵀ (a × b)`` for ``N = U − (h/2)[ω̄×]``).

    Parameters
    ----------
    times : (nt,)
    position0 : (3,)
        Position of O in N.
    quaternions : (nt, 4)
        Attitude from :func:`cayley_attitude`.
    velocity, angular_velocity : (nt, 3)
        ``v`` and ``ω`` at the step times, B components.

    Returns
    -------
    (nt, 3) array
    """
    from .kinematics import quaternion_to_matrix

    rot = quaternion_to_matrix(quaternions)
    h = np.diff(np.asarray(times, dtype=float))[:, None]
    vbar = 0.5 * (velocity[1:] + velocity[:-1])
    wbar = 0.5 * (angular_velocity[1:] + angular_velocity[:-1])
    step = (vbar + 0.5 * h * np.cross(wbar, vbar)) / (
        1.0 + 0.25 * h * h * np.einsum("ni,ni->n", wbar, wbar)[:, None]
    )
    out = np.empty((times.shape[0], 3))
    out[0] = position0
    out[1:] = position0 + np.cumsum(h * np.einsum("nab,nb->na", rot[:-1], step), axis=0)
    return out


def solve_ivp_reference(
    fun: Callable[[float, np.ndarray], np.ndarray],
    t_end: float,
    y0: np.ndarray,
    t_eval: np.ndarray,
    *,
    method: str = "DOP853",
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> tuple[np.ndarray, int]:
    """Adaptive reference solution with :func:`scipy.integrate.solve_ivp`.

    Returns
    -------
    y : (len(t_eval), n) array
    n_evaluations : int

    Raises
    ------
    RuntimeError
        If the solver fails (its message included).
    """
    if method not in SCIPY_METHODS:
        raise ValueError(f"unknown scipy method {method!r}; use one of {SCIPY_METHODS}")
    from scipy.integrate import solve_ivp  # only the adaptive methods need it

    sol = solve_ivp(
        fun,
        (0.0, t_end),
        y0,
        method=method,
        t_eval=t_eval,
        rtol=rtol,
        atol=atol,
        dense_output=False,
    )
    if not sol.success:
        raise RuntimeError(f"solve_ivp ({method}) failed: {sol.message}")
    return sol.y.T.copy(), int(sol.nfev)
