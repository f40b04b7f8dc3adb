"""The compiled generalized-α step loop of the prescribed-motion modal system.

The modal system of a prescribed motion, ``q̈ + G(t) q̇ + K(t) q = r(t)``, has
time-dependent matrices that are fixed linear combinations of a few constant
ν × ν matrices (:func:`flexbody.dynamics.equations.prescribed_modal_system_terms`)::

    G_n = G₀ + Σ_p g_coef[n, p] g_basis[p],   K_n = K₀ + Σ_p k_coef[n, p] k_basis[p].

:func:`generalized_alpha_steps` runs the generalized-α recurrence of
:func:`flexbody.dynamics.integrators.generalized_alpha` over a chunk of steps from
these coefficients: per step it forms ``G_n``, ``K_n`` and
``L_n = (1−α_m) U + (1−α_f)(γ h G_n + β h² K_n)``, solves
``L_n a_{n+1} = r_n − K_n q_f − G_n v_f − α_m a_n`` by Gaussian elimination with
partial pivoting and applies the Newmark updates.  It is written in the subset of
Python that numba compiles, and it is the specification of two compiled versions:

* **C** (``flexbody/dynamics/_compiled_loops.c``, the extension module
  ``flexbody.dynamics._compiled_loops``): the same operations in the same order,
  compiled ahead of time by ``pip install`` where a C compiler is present (``setup.py``;
  optional: the install goes on without it).  It imports in about a millisecond, so the
  integrator uses it for every run, however short.  ``FLEXBODY_NO_COMPILED`` disables it.
* **numba** (``cache=True``: compiled once per machine, then loaded from the cache), where
  numba is installed.  numba costs about 0.4 s once per process (its import, 0.2 s, and
  the first call, which loads the cached machine code and initializes numba's CPU target,
  0.2 s), so without the C module the integrator uses it only where that pays
  (:data:`flexbody.dynamics.integrators.COMPILED_MIN_WORK`) or once it is warm.
  ``FLEXBODY_NO_NUMBA`` disables it.

:func:`compiled_steps` returns the C function where the module imports, else the numba
one, else None; :func:`compiled_loop` says which (``"c"``, ``"numba"`` or None);
:func:`c_steps` and :func:`numba_steps` each resolve one.  Both compiled versions equal the
plain-Python function bit for bit on this hardware (tested to 1e-13 relative), and the
plain-Python function is what the tests run against the numpy path on machines with
neither (slowly, on a few steps).

Both are optional: ``import flexbody.dynamics`` and every path work without them (the
numpy affine-map loop behind :func:`flexbody.dynamics.integrators.generalized_alpha` is
the fallback, same scheme, same answers to round-off).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import warnings

import numpy as np

__all__ = [
    "generalized_alpha_steps",
    "compiled_steps",
    "compiled_loop",
    "c_loops",
    "c_steps",
    "numba_steps",
    "compiled_is_warm",
    "mark_warm",
    "disable_compiled",
    "interrupts_held",
    "DISABLE_ENV",
    "DISABLE_COMPILED_ENV",
]

#: Set this environment variable (to anything but "" or "0") to never use numba.
DISABLE_ENV = "FLEXBODY_NO_NUMBA"
#: Set this one (likewise) to never use the C loops (``flexbody.dynamics._compiled_loops``).
DISABLE_COMPILED_ENV = "FLEXBODY_NO_COMPILED"

_COMPILED: list = []  # [numba dispatcher or None] once resolved
_C_LOOPS: list = []  # [the C extension module or None] once resolved
_WARM: list = []  # [True] once the compiled kernel has run in this process


def generalized_alpha_steps(
    g_const: np.ndarray,
    g_coef: np.ndarray,
    g_basis: np.ndarray,
    k_const: np.ndarray,
    k_coef: np.ndarray,
    k_basis: np.ndarray,
    r: np.ndarray,
    h: np.ndarray,
    params: np.ndarray,
    x: np.ndarray,
    slot: np.ndarray,
    out: np.ndarray,
) -> int:
    """Run m generalized-α steps of ``q̈ + G q̇ + K q = r`` from the state ``x``.

    Parameters
    ----------
    g_const, k_const : (ν, ν) arrays
        Constant parts of G [1/time] and K [1/time²].
    g_coef : (m, pg) array, g_basis : (pg, ν, ν) array
        Time-dependent part of G at the steps' balance times ``t_{n+1−α_f}``.
    k_coef : (m, pk) array, k_basis : (pk, ν, ν) array
        The same for K.
    r : (m, ν) array
        Right-hand sides at the balance times.
    h : (m,) array
        Step sizes [time].
    params : (4,) array
        ``(α_m, α_f, γ, β)``.
    x : (3ν,) array
        State ``(q, q̇, q̈)`` before the first step; overwritten with the state
        after the last.
    slot : (m,) int array
        Row of ``out`` that receives the state after step j, or −1 (not kept).
    out : (rows, 3ν) array
        Kept states (written in place).

    Returns
    -------
    int
        −1 on success, else the index j of the first step whose matrix ``L``
        is singular (the states up to it are written).
    """
    nu = g_const.shape[0]
    m = h.shape[0]
    pg = g_coef.shape[1]
    pk = k_coef.shape[1]
    am = params[0]
    af = params[1]
    gamma = params[2]
    beta = params[3]
    gmat = np.empty((nu, nu))
    kmat = np.empty((nu, nu))
    lhs = np.empty((nu, nu))
    rhs = np.empty(nu)
    qf = np.empty(nu)
    vf = np.empty(nu)
    for j in range(m):
        hj = h[j]
        c_q = hj * hj * (0.5 - beta)
        c_v = hj * (1.0 - gamma)
        lg = (1.0 - af) * gamma * hj
        lk = (1.0 - af) * beta * hj * hj
        # G_n and K_n term by term, each basis matrix read contiguously (the same
        # additions in the same order per entry as summing over p innermost)
        for a in range(nu):
            for b in range(nu):
                gmat[a, b] = g_const[a, b]
                kmat[a, b] = k_const[a, b]
        for p in range(pg):
            cg = g_coef[j, p]
            for a in range(nu):
                for b in range(nu):
                    gmat[a, b] += cg * g_basis[p, a, b]
        for p in range(pk):
            ck = k_coef[j, p]
            for a in range(nu):
                for b in range(nu):
                    kmat[a, b] += ck * k_basis[p, a, b]
        for a in range(nu):
            for b in range(nu):
                lhs[a, b] = lg * gmat[a, b] + lk * kmat[a, b]
            lhs[a, a] += 1.0 - am
        for i in range(nu):
            qi = x[i]
            vi = x[nu + i]
            ai = x[2 * nu + i]
            qf[i] = qi + (1.0 - af) * (hj * vi + c_q * ai)
            vf[i] = vi + (1.0 - af) * c_v * ai
        for a in range(nu):
            acc = r[j, a] - am * x[2 * nu + a]
            for b in range(nu):
                acc -= kmat[a, b] * qf[b] + gmat[a, b] * vf[b]
            rhs[a] = acc
        # Gaussian elimination with partial pivoting, in place on lhs / rhs
        for c in range(nu):
            piv = c
            big = abs(lhs[c, c])
            for i in range(c + 1, nu):
                val = abs(lhs[i, c])
                if val > big:
                    big = val
                    piv = i
            if big == 0.0:
                return j
            if piv != c:
                for b in range(c, nu):
                    tmp = lhs[c, b]
                    lhs[c, b] = lhs[piv, b]
                    lhs[piv, b] = tmp
                tmp = rhs[c]
                rhs[c] = rhs[piv]
                rhs[piv] = tmp
            inv = 1.0 / lhs[c, c]
            for i in range(c + 1, nu):
                f = lhs[i, c] * inv
                if f != 0.0:
                    for b in range(c + 1, nu):
                        lhs[i, b] -= f * lhs[c, b]
                    rhs[i] -= f * rhs[c]
        for c in range(nu - 1, -1, -1):
            acc = rhs[c]
            for b in range(c + 1, nu):
                acc -= lhs[c, b] * rhs[b]
            rhs[c] = acc / lhs[c, c]
        bh2 = beta * hj * hj
        gh = gamma * hj
        for i in range(nu):
            qi = x[i]
            vi = x[nu + i]
            ai = x[2 * nu + i]
            anew = rhs[i]
            x[i] = qi + hj * vi + c_q * ai + bh2 * anew
            x[nu + i] = vi + c_v * ai + gh * anew
            x[2 * nu + i] = anew
        row = slot[j]
        if row >= 0:
            for i in range(3 * nu):
                out[row, i] = x[i]
    return -1


def _disabled(env: str) -> bool:
    return os.environ.get(env, "") not in ("", "0")


def c_loops():
    """The C extension ``flexbody.dynamics._compiled_loops``, or None.

    None when ``FLEXBODY_NO_COMPILED`` is set or the module was not built (no C compiler
    at install time).  The import is attempted once per process (about 1 ms).
    """
    if _disabled(DISABLE_COMPILED_ENV):
        return None
    if not _C_LOOPS:
        try:
            from . import _compiled_loops
        except ImportError:
            _C_LOOPS.append(None)
        else:
            _C_LOOPS.append(_compiled_loops)
    return _C_LOOPS[0]


def c_steps():
    """The C :func:`generalized_alpha_steps` (same arguments, same numbers), or None."""
    module = c_loops()
    return None if module is None else module.generalized_alpha_steps


def numba_steps():
    """The numba-compiled :func:`generalized_alpha_steps`, or None.

    None when ``FLEXBODY_NO_NUMBA`` is set, numba does not import, or it
    fails to compile the kernel (then the numpy path runs: same answers).
    Resolved once per process; numba is imported only here.
    """
    if _disabled(DISABLE_ENV):
        return None
    if not _COMPILED:
        try:
            import numba
        except ImportError:
            _COMPILED.append(None)
        else:
            try:
                _COMPILED.append(
                    numba.njit(cache=True, nogil=True, error_model="numpy")(generalized_alpha_steps)
                )
            except Exception:  # noqa: BLE001 - any numba failure means: use numpy
                _COMPILED.append(None)
    return _COMPILED[0]


def compiled_steps():
    """The compiled :func:`generalized_alpha_steps`: C where built, else numba, else None.

    Resolving it may import numba (0.2 s) where the C module is missing; which one it is
    says :func:`compiled_loop`.
    """
    kernel = c_steps()
    return kernel if kernel is not None else numba_steps()


def compiled_loop() -> str | None:
    """Which compiled loop :func:`compiled_steps` gives: ``"c"``, ``"numba"`` or None."""
    if c_steps() is not None:
        return "c"
    return "numba" if numba_steps() is not None else None


def compiled_is_warm() -> bool:
    """True once the numba kernel has run in this process (numba's start-up is paid).

    Never imports numba.
    """
    return bool(_WARM) and not _disabled(DISABLE_ENV)


def mark_warm() -> None:
    """Record that the numba kernel ran (called by the integrator after a run)."""
    if not _WARM:
        _WARM.append(True)


def disable_compiled(reason: str) -> None:
    """Stop using the numba kernel in this process (it failed: ``reason``), with a warning."""
    warnings.warn(
        f"flexbody: the numba step kernel failed ({reason}); using the numpy loop "
        f"(same answers, slower). Set {DISABLE_ENV}=1 to skip numba.",
        RuntimeWarning,
        stacklevel=3,
    )
    _COMPILED[:] = [None]
    _WARM.clear()


@contextlib.contextmanager
def interrupts_held():
    """Hold Ctrl-C (SIGINT) while the kernel may be compiling, and raise it after.

    numba compiles on the first call, and a KeyboardInterrupt raised inside its ctypes
    callbacks is swallowed ("Exception ignored on calling ctypes callback function"):
    the compilation then fails, the integrator falls back to numpy and the run goes on
    as if no one had pressed Ctrl-C.  Here the signal is only recorded, and
    KeyboardInterrupt is raised once the call returns or fails.  The compiled loop
    itself cannot be interrupted mid-call anyway (Python handles signals between the
    calls), so holding costs nothing in response time.  Outside the main thread, or
    where SIGINT is not handled by Python, nothing is changed.
    """
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or not callable(previous):
        yield
        return
    received: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, _frame: received.append(signum))
    try:
        yield
    except Exception:
        if received:
            raise KeyboardInterrupt from None
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        raise KeyboardInterrupt
