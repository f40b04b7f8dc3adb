"""The optional compiled step loop (``flexbody/dynamics/step_kernel.py``) against the numpy paths.

``simulate_prescribed(path="fast")`` runs the generalized-α loop compiled (in C where the
extension is built, else with numba where it is installed and pays) and on the numpy
affine maps otherwise (``FLEXBODY_NO_COMPILED`` and ``FLEXBODY_NO_NUMBA`` force numpy).
The tests here are those of the numba kernel and the numpy loops: they disable the C loop
where it would run instead (``tests/dynamics/test_compiled_loops.py`` tests that one).
Both evaluate the same scheme, so they must agree to round-off: tolerance 1e-10 of
each history's peak, as in ``test_fast_path.py`` (round-off grows with the step count to
~1e-13 here; a wrong coefficient or a step off by one shows as O(dt) = 1e-3 or more).
The kernel's code is also run as plain Python (no numba needed) on short runs, so
its algorithm is tested on every machine; the numba tests skip cleanly when
numba is missing.  All are checked against the step-by-step reference path,
an independent implementation of the step (``generalized_alpha(path="reference")``:
the system at one balance time, one ν × ν solve per step).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from flexbody.core.errors import SceneError
from flexbody.dynamics import equations as eqs
from flexbody.dynamics import integrators, step_kernel
from flexbody.dynamics.motion import SpinUp
from flexbody.dynamics.simulate import simulate_prescribed

from ..reference_models import beam_reference
from .test_equations import _particle_body
from .test_fast_path import TOL, _close, _compare, _Wobble

HAVE_NUMBA = step_kernel.numba_steps() is not None
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (optional)")


def _numpy_only(monkeypatch):
    """No compiled loop from here on: neither the C module nor numba."""
    monkeypatch.setenv(step_kernel.DISABLE_ENV, "1")
    monkeypatch.setenv(step_kernel.DISABLE_COMPILED_ENV, "1")


def _numba_or_stand_in(monkeypatch):
    """The C loop off, so that "auto" resolves the numba slot (or a stand-in put there)."""
    monkeypatch.setenv(step_kernel.DISABLE_COMPILED_ENV, "1")


def _beam():
    return beam_reference.cantilever(
        n_elements=8, n_modes_per_plane=2, ei_chord=1.0, ei_flap=2.0
    ).model


def _general_case():
    model, _ = _particle_body()
    kw = dict(
        dt=0.005,
        damping_ratio=[0.01, 0.02, 0.0],
        modal_force=lambda t: np.array([np.sin(t), 0.0, 0.1]),
        q0=[0.01, -0.02, 0.0],
        qdot0=[0.0, 0.1, 0.0],
    )
    return model, _Wobble(), 3.0, kw


@needs_numba
@pytest.mark.parametrize("motion_stiffness", [True, False])
def test_compiled_equals_numpy_and_reference_spin_up(monkeypatch, motion_stiffness):
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.5 * model.omega[0], rise_time=10.0)
    kw = dict(dt=0.01, output_interval=0.05, motion_stiffness=motion_stiffness)
    compiled = simulate_prescribed(model, motion, 15.0, kernel="numba", **kw)
    assert compiled.info["kernel"] == "numba"
    _numpy_only(monkeypatch)
    numpy_path = simulate_prescribed(model, motion, 15.0, **kw)
    assert numpy_path.info["kernel"] == "numpy"
    ref = simulate_prescribed(model, motion, 15.0, path="reference", **kw)
    _compare(compiled, numpy_path)
    _compare(compiled, ref)


@needs_numba
def test_compiled_equals_numpy_general_motion_damping_forces(monkeypatch):
    # all 21 sets, a 6-DOF motion known only through state(t), damping, modal forces
    model, motion, t_end, kw = _general_case()
    compiled = simulate_prescribed(model, motion, t_end, kernel="numba", **kw)
    assert compiled.info["kernel"] == "numba"
    _numpy_only(monkeypatch)
    _compare(compiled, simulate_prescribed(model, motion, t_end, **kw))
    monkeypatch.setattr(integrators, "AFFINE_MAX_MODES", 0)  # the per-step-solve numpy loop
    _compare(compiled, simulate_prescribed(model, motion, t_end, **kw))


@pytest.mark.parametrize("max_modes", [16, 0])
def test_numpy_fallback_equals_reference(monkeypatch, max_modes):
    # without numba and the C loop (forced): both numpy loops against the reference path
    _numpy_only(monkeypatch)
    monkeypatch.setattr(integrators, "AFFINE_MAX_MODES", max_modes)
    model, motion, t_end, kw = _general_case()
    fast = simulate_prescribed(model, motion, t_end, **kw)
    assert fast.info["kernel"] == "numpy"
    _compare(fast, simulate_prescribed(model, motion, t_end, path="reference", **kw))


def _system_terms(model, motion, motion_stiffness=True, damping=0.02):
    from flexbody.dynamics.kinematics import frame_history

    terms = eqs.body_terms(model, motion_stiffness=motion_stiffness, damping_ratio=damping)

    def system_terms(t):
        return eqs.prescribed_modal_system_terms(terms, frame_history(motion, t))

    return system_terms


@pytest.mark.parametrize("motion_stiffness", [True, False])
def test_plain_python_kernel_equals_numpy_affine(motion_stiffness):
    # the kernel's source run by the interpreter (what numba compiles), unequal
    # steps and a subset of kept states: against the numpy affine maps
    model, motion, _, _ = _general_case()
    system_terms = _system_terms(model, motion, motion_stiffness)
    times = np.cumsum(np.r_[0.0, np.linspace(0.004, 0.006, 120)])
    keep = np.arange(0, times.shape[0], 7)
    q0, v0 = np.array([0.01, -0.02, 0.0]), np.array([0.0, 0.1, 0.0])
    python = integrators._combined_compiled(
        step_kernel.generalized_alpha_steps, system_terms, times, q0, v0, 0.8, keep
    )

    affine = integrators.generalized_alpha(
        system_terms, times, q0, v0, 0.8, keep=keep, kernel="numpy"
    )
    reference = integrators.generalized_alpha(
        system_terms, times, q0, v0, 0.8, keep=keep, path="reference"
    )
    for a, b, c in zip(python, affine, reference, strict=True):
        _close(a, b)
        _close(a, c)


def test_modal_system_terms_rebuild_the_batch_matrices():
    # G, K from the coefficient form against the per-instant system (1e-12 relative)
    model, _ = _particle_body()
    terms = eqs.body_terms(model, damping_ratio=0.05)
    motion = _Wobble()
    times = np.array([0.0, 0.7, 1.9])
    from flexbody.dynamics.kinematics import frame_history

    g, k, r = eqs.modal_system_matrices(
        eqs.prescribed_modal_system_terms(terms, frame_history(motion, times))
    )
    for i, t in enumerate(times):
        g1, k1, r1 = eqs.prescribed_modal_system(terms, motion.state(float(t)))
        np.testing.assert_allclose(g[i], g1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(k[i], k1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(r[i], r1, rtol=1e-12, atol=1e-12)


def test_modal_system_matrices_add_full_constant_parts():
    # non-diagonal G₀, K₀ (the kernel reads them whole): G_n = G₀ + Σ_p c[n, p] B[p], by loops
    rng = np.random.default_rng(3)
    n, nu, pg, pk = 4, 3, 2, 5
    system = eqs.ModalSystemTerms(
        g_const=rng.standard_normal((nu, nu)),
        g_coef=rng.standard_normal((n, pg)),
        g_basis=rng.standard_normal((pg, nu, nu)),
        k_const=rng.standard_normal((nu, nu)),
        k_coef=rng.standard_normal((n, pk)),
        k_basis=rng.standard_normal((pk, nu, nu)),
        r=rng.standard_normal((n, nu)),
    )
    g, k, r = eqs.modal_system_matrices(system)
    for i in range(n):
        g1 = system.g_const + sum(system.g_coef[i, p] * system.g_basis[p] for p in range(pg))
        k1 = system.k_const + sum(system.k_coef[i, p] * system.k_basis[p] for p in range(pk))
        np.testing.assert_allclose(g[i], g1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(k[i], k1, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(r, system.r)


def _singular_terms(h: float):
    # ρ∞ = 1 (α_m = α_f = γ = ½, β = ¼) and h = ½: K = −16 U makes
    # L = (1−α_m) U + (1−α_f) β h² K = ½ U − ½ U vanish exactly, from t_f > 1.1 on
    par = integrators.generalized_alpha_parameters(1.0)
    kval = -(1.0 - par.alpha_m) / ((1.0 - par.alpha_f) * par.beta * h * h)
    assert kval == -16.0
    nu = 2

    def system_terms(t):
        n = t.shape[0]
        return eqs.ModalSystemTerms(
            g_const=np.zeros((nu, nu)),
            g_coef=np.zeros((n, 0)),
            g_basis=np.zeros((0, nu, nu)),
            k_const=np.zeros((nu, nu)),
            k_coef=np.where(t > 1.1, kval, 0.0)[:, None],
            k_basis=np.eye(nu)[None],
            r=np.ones((n, nu)),
        )

    return system_terms


@pytest.mark.parametrize("kernel", [pytest.param("numba", marks=needs_numba), "python", "numpy"])
def test_singular_step_matrix_is_reported(monkeypatch, kernel):
    h = 0.5
    times = np.arange(0.0, 3.0 + h / 2, h)
    system_terms = _singular_terms(h)
    # the step from t = 1 (balance at t_f = 1.25) is the first with L = 0
    with pytest.raises(np.linalg.LinAlgError, match="singular step matrix at t = 1$"):
        if kernel == "python":
            integrators._combined_compiled(
                step_kernel.generalized_alpha_steps,
                system_terms,
                times,
                np.zeros(2),
                np.zeros(2),
                1.0,
                None,
            )
        else:
            if kernel == "numpy":
                monkeypatch.setattr(integrators, "AFFINE_MAX_MODES", 0)
            integrators.generalized_alpha(
                system_terms, times, np.zeros(2), np.zeros(2), 1.0, kernel=kernel
            )


def test_compiled_required_but_disabled_is_a_clear_error(monkeypatch):
    monkeypatch.setenv(step_kernel.DISABLE_ENV, "1")
    model = _beam()
    system_terms = _system_terms(model, SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0))
    with pytest.raises(RuntimeError, match="numba kernel is not available"):
        integrators.generalized_alpha(
            system_terms, np.linspace(0, 1, 11), np.zeros(4), np.zeros(4), kernel="numba"
        )
    with pytest.raises(ValueError, match="kernel must be one of"):
        integrators.generalized_alpha(
            system_terms, np.linspace(0, 1, 11), np.zeros(4), np.zeros(4), kernel="fortran"
        )


#: Python source: a one-mode model ``m`` from arrays (needs ``np`` and ``dynamics``).
_ONE_MODE_MODEL = (
    "m = dynamics.FlexibleBodyModel.from_arrays(omega=[1.0], mass=1.0,\n"
    "    first_moment=np.zeros(3), inertia=np.eye(3), modal_momentum=np.zeros((1, 3)),\n"
    "    modal_first_moment=np.eye(3)[None], modal_second_moment=np.eye(3)[None, None],\n"
    "    motion_stiffness=-np.ones((21, 1, 1)))\n"
)


def test_numba_is_never_imported_without_need():
    # `import flexbody.dynamics` and a numpy-path run (FLEXBODY_NO_NUMBA, the C loop off)
    # never import numba
    code = (
        "import os, sys, numpy as np\n"
        "os.environ['FLEXBODY_NO_NUMBA'] = '1'\n"
        "os.environ['FLEXBODY_NO_COMPILED'] = '1'\n"
        "import flexbody.dynamics as dynamics\n"
        "assert 'numba' not in sys.modules\n"
        "from flexbody.dynamics.simulate import simulate_prescribed\n"
        + _ONE_MODE_MODEL
        + "r = simulate_prescribed(m, dynamics.SpinUp([0, 0, 1], 1.0, 1.0), 1.0, dt=0.1)\n"
        "assert r.info['kernel'] == 'numpy', r.info\n"
        "assert 'numba' not in sys.modules\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert TOL == 1e-10


def test_kernel_choice_is_checked(monkeypatch):
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0)
    with pytest.raises(SceneError, match="kernel must be one of auto, c, numba, numpy"):
        simulate_prescribed(model, motion, 1.0, dt=0.1, kernel="fortran")
    monkeypatch.setenv(step_kernel.DISABLE_ENV, "1")
    with pytest.raises(SceneError, match="numba is not available"):
        simulate_prescribed(model, motion, 1.0, dt=0.1, kernel="numba")


@needs_numba
def test_auto_uses_numba_where_it_pays(monkeypatch):
    # without the C loop: a long run (work above COMPILED_MIN_WORK) or a warm kernel: numba;
    # else numpy
    _numba_or_stand_in(monkeypatch)
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0)
    monkeypatch.setattr(step_kernel, "_WARM", [])
    short = simulate_prescribed(model, motion, 1.0, dt=0.01)
    assert short.info["kernel"] == "numpy"
    monkeypatch.setattr(integrators, "COMPILED_MIN_WORK", 100 * 64)
    long = simulate_prescribed(model, motion, 1.0, dt=0.01)
    assert long.info["kernel"] == "numba"
    monkeypatch.setattr(integrators, "COMPILED_MIN_WORK", 2**22)
    assert simulate_prescribed(model, motion, 1.0, dt=0.01).info["kernel"] == "numba"  # warm
    _compare(long, short)


def test_failing_compiled_kernel_falls_back_to_numpy(monkeypatch):
    # a kernel that cannot run (as numba failing to compile or load its cache): a warning,
    # the numpy loop's answer, and numba not tried again in the process
    def broken(*args):
        raise RuntimeError("cannot cache function: no locator available")

    monkeypatch.delenv(step_kernel.DISABLE_ENV, raising=False)  # a stand-in kernel, not numba
    _numba_or_stand_in(monkeypatch)
    monkeypatch.setattr(step_kernel, "_COMPILED", [broken])
    monkeypatch.setattr(step_kernel, "_WARM", [True])
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0)
    with pytest.warns(RuntimeWarning, match="numba step kernel failed.*no locator"):
        res = simulate_prescribed(model, motion, 1.0, dt=0.01)
    assert res.info["kernel"] == "numpy"
    assert step_kernel.compiled_steps() is None
    monkeypatch.setenv(step_kernel.DISABLE_ENV, "1")
    _compare(res, simulate_prescribed(model, motion, 1.0, dt=0.01, path="reference"))


def _kernel_interrupted_in_a_ctypes_callback(*args):
    """What numba's first call did when Ctrl-C came during compilation (seen in CI): the
    KeyboardInterrupt is raised inside a ctypes callback (its object-cache notifier),
    where Python prints "Exception ignored" and drops it; the compilation then fails."""
    import ctypes
    import signal
    import threading

    def notify():
        # to this (the main) thread itself, so that the handler runs here, inside the
        # callback, and not when another thread of the process happens to take the signal
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
        for _ in range(100_000):  # Python runs the handler here, inside the callback
            pass

    ctypes.CFUNCTYPE(None)(notify)()
    raise RuntimeError("numba: compilation failed")


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_ctypes_callback_drops_an_interrupt():
    # the mechanism itself, unheld: the interrupt is lost, only the failure comes out
    with pytest.raises(RuntimeError, match="compilation failed"):
        _kernel_interrupted_in_a_ctypes_callback()


def test_interrupt_while_numba_compiles_is_not_lost(monkeypatch):
    # held during the first (compiling) call, the interrupt is raised after it, instead of
    # the run falling back to numpy as if no one had pressed Ctrl-C
    monkeypatch.delenv(step_kernel.DISABLE_ENV, raising=False)  # a stand-in kernel, not numba
    _numba_or_stand_in(monkeypatch)
    monkeypatch.setattr(step_kernel, "_COMPILED", [_kernel_interrupted_in_a_ctypes_callback])
    monkeypatch.setattr(step_kernel, "_WARM", [])
    monkeypatch.setattr(integrators, "COMPILED_MIN_WORK", 0)
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0)
    with pytest.raises(KeyboardInterrupt):
        simulate_prescribed(model, motion, 1.0, dt=0.01)
    assert step_kernel.compiled_steps() is _kernel_interrupted_in_a_ctypes_callback  # kept


def test_errors_of_the_inputs_are_not_taken_for_numba_failures(monkeypatch):
    # a modal force of the wrong size raises its own SceneError on the compiled path
    # (the kernel here: its source, uncompiled); numba stays in use
    monkeypatch.delenv(step_kernel.DISABLE_ENV, raising=False)  # a stand-in kernel, not numba
    _numba_or_stand_in(monkeypatch)
    monkeypatch.setattr(step_kernel, "_COMPILED", [step_kernel.generalized_alpha_steps])
    monkeypatch.setattr(step_kernel, "_WARM", [True])
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0)
    ok = simulate_prescribed(model, motion, 0.2, dt=0.01)
    assert ok.info["kernel"] == "numba"  # what the numba kernel would report
    with pytest.raises(SceneError, match="modal_force"):
        simulate_prescribed(model, motion, 0.2, dt=0.01, modal_force=lambda t: np.zeros(3))
    assert step_kernel.compiled_steps() is step_kernel.generalized_alpha_steps


def test_without_numba_installed_everything_runs_on_numpy():
    # numba made unimportable and the C loop off (as on a machine without either):
    # kernel="auto" on a run long enough to want numba falls back to numpy quietly,
    # kernel="numba" is a clear error
    code = (
        "import os, sys, warnings\n"
        "os.environ['FLEXBODY_NO_COMPILED'] = '1'\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('numba', 'llvmlite'):\n"
        "            raise ImportError(name + ' blocked')\n"
        "sys.meta_path.insert(0, Block())\n"
        "warnings.simplefilter('error')\n"
        "import numpy as np\nimport flexbody.dynamics as dynamics\n"
        "from flexbody.dynamics import integrators, step_kernel\n"
        "from flexbody.core.errors import SceneError\n"
        "from flexbody.dynamics.simulate import simulate_prescribed\n"
        "assert step_kernel.compiled_steps() is None\n"
        "integrators.COMPILED_MIN_WORK = 1\n"
        + _ONE_MODE_MODEL
        + "motion = dynamics.SpinUp([0, 0, 1], 1.0, 1.0)\n"
        "r = simulate_prescribed(m, motion, 1.0, dt=0.1)\n"
        "assert r.info['kernel'] == 'numpy', r.info\n"
        "try:\n"
        "    simulate_prescribed(m, motion, 1.0, dt=0.1, kernel='numba')\n"
        "except SceneError as exc:\n"
        "    assert 'numba is not available' in str(exc)\n"
        "else:\n"
        "    raise AssertionError('kernel=numba without numba must fail')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_compiled_path_across_chunks(monkeypatch):
    # runs longer than one kernel call (_KERNEL_CHUNK steps) carry the state across calls:
    # chunks of 7 steps against one call, the kernel's source uncompiled (round-off only)
    model, motion, _, _ = _general_case()
    system_terms = _system_terms(model, motion)
    times = np.linspace(0.0, 0.5, 101)
    keep = np.arange(0, 101, 3)
    q0, v0 = np.array([0.01, -0.02, 0.0]), np.array([0.0, 0.1, 0.0])
    args = (step_kernel.generalized_alpha_steps, system_terms, times, q0, v0, 0.9, keep)
    whole = integrators._combined_compiled(*args)
    monkeypatch.setattr(integrators, "_KERNEL_CHUNK", 7)
    chunked = integrators._combined_compiled(*args)
    for a, b in zip(chunked, whole, strict=True):
        _close(a, b, tol=1e-13)
