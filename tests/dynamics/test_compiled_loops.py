"""The C step loops (``flexbody/dynamics/_compiled_loops.c``) against their Python source.

The extension ``flexbody.dynamics._compiled_loops`` translates
:func:`flexbody.dynamics.step_kernel.generalized_alpha_steps` and
:func:`flexbody.dynamics.sweep_kernel.batched_frame_steps` operation for operation, with the
additions in the same order, and is built with ``-ffp-contract=off`` (no fused
multiply-add, which would round once where Python rounds twice).  So its answers are the
plain-Python functions' (the reference here, run by the interpreter on the same arrays) to
the last bit on IEEE-754 hardware; the tests allow 1e-13 relative (of each array's peak),
room only for a platform whose compiler or ``sqrt`` rounds differently, while a wrong
coefficient, sign or index shows as 1e-3 or more.  Then the selection: ``kernel="auto"``
runs the C loop whenever it is built (it equals the numpy loop to the engine's 1e-10 of
peak, ``tests/dynamics/test_fast_path.py``), ``FLEXBODY_NO_COMPILED`` turns it off, and
``kernel="c"`` without it is a clear error.

The tests of the C functions skip (saying why) where the extension is not built; CI sets
``FLEXBODY_REQUIRE_COMPILED=1``, under which a missing extension fails
:func:`test_extension_is_built_where_required` instead of skipping quietly.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from flexbody.core.errors import SceneError
from flexbody.dynamics import integrators, step_kernel, sweep_kernel
from flexbody.dynamics.motion import SpinUp
from flexbody.dynamics.simulate import simulate_prescribed

from ..reference_models import beam_reference
from .test_fast_path import TOL, _compare

try:
    from flexbody.dynamics import _compiled_loops
except ImportError:  # not built: no C compiler at install time
    _compiled_loops = None

#: Set (to anything but "" or "0") where the extension must be there (CI).
REQUIRE_ENV = "FLEXBODY_REQUIRE_COMPILED"
#: Relative tolerance against the plain-Python loops (see the module docstring).
RTOL = 1e-13

needs_c = pytest.mark.skipif(
    _compiled_loops is None,
    reason="the C extension flexbody.dynamics._compiled_loops is not built "
    "(`pip install -e .` with a C compiler builds it)",
)


def test_extension_is_built_where_required():
    # never skipped: under FLEXBODY_REQUIRE_COMPILED=1 (CI) a lost extension is a failure
    if os.environ.get(REQUIRE_ENV, "") in ("", "0"):
        return
    assert _compiled_loops is not None, (
        f"{REQUIRE_ENV} is set but flexbody.dynamics._compiled_loops does not import: "
        "`pip install -e .` did not build it (is a C compiler installed?)"
    )
    assert step_kernel.c_steps() is _compiled_loops.generalized_alpha_steps


def _close(got: np.ndarray, want: np.ndarray, rtol: float = RTOL) -> None:
    """Equal to ``rtol`` of the reference's peak (NaN where the reference is NaN)."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    assert np.array_equal(np.isnan(got), np.isnan(want))
    assert np.array_equal(np.isinf(got), np.isinf(want))
    finite = np.isfinite(want)
    if finite.any():
        scale = max(float(np.max(np.abs(want[finite]))), 1e-300)
        assert np.max(np.abs(got[finite] - want[finite])) <= rtol * scale
    assert np.array_equal(got[~finite], want[~finite], equal_nan=True)


# ------------------------------------------------------- the single-scene loop
def _random_system(rng, nu: int, m: int, pg: int = 2, pk: int = 4):
    """A stable random system: K₀ = diag(ω²) plus small coupled parts, G small."""
    omega2 = rng.uniform(1.0, 400.0, nu)
    return dict(
        g_const=0.05 * rng.standard_normal((nu, nu)) + np.diag(rng.uniform(0.0, 0.2, nu)),
        g_coef=rng.standard_normal((m, pg)),
        g_basis=0.1 * rng.standard_normal((pg, nu, nu)),
        k_const=np.diag(omega2) + 0.1 * rng.standard_normal((nu, nu)),
        k_coef=rng.standard_normal((m, pk)),
        k_basis=0.2 * rng.standard_normal((pk, nu, nu)),
        r=rng.standard_normal((m, nu)),
        h=rng.uniform(0.002, 0.006, m),
    )


def _params(rho_inf: float) -> np.ndarray:
    par = integrators.generalized_alpha_parameters(rho_inf)
    return np.array([par.alpha_m, par.alpha_f, par.gamma, par.beta])


def _run_single(function, system: dict, params, x0, slot, rows: int):
    x = np.array(x0, dtype=float)
    out = np.full((rows, x.shape[0]), -7.0)  # rows never written keep -7
    failed = function(*system.values(), params, x, slot, out)
    return failed, x, out


@needs_c
@pytest.mark.parametrize("nu", [1, 3, 8, 17])
def test_c_single_scene_loop_equals_its_python_source(nu):
    rng = np.random.default_rng(10 + nu)
    m = 300 if nu < 17 else 120
    system = _random_system(rng, nu, m)
    slot = np.full(m, -1, dtype=np.int64)
    kept = np.sort(rng.choice(m, size=m // 4, replace=False))
    slot[kept] = np.arange(kept.size)
    slot[-1] = kept.size  # the last step kept too
    x0 = 0.01 * rng.standard_normal(3 * nu)
    params = _params(0.8)
    want = _run_single(step_kernel.generalized_alpha_steps, system, params, x0, slot, m)
    got = _run_single(_compiled_loops.generalized_alpha_steps, system, params, x0, slot, m)
    assert got[0] == want[0] == -1
    assert np.abs(want[1][:nu]).max() > 0
    _close(got[1], want[1])
    _close(got[2], want[2])
    assert np.all(got[2][kept.size + 1 :] == -7.0)  # only the slots' rows are written


@needs_c
def test_c_single_scene_loop_reports_the_singular_step():
    # ρ∞ = 1, h = ½ and K = −16 U from step 3 on make L = ½ U − ½ U = 0 exactly
    nu, m, h = 2, 6, 0.5
    params = _params(1.0)
    kval = -(1.0 - params[0]) / ((1.0 - params[1]) * params[3] * h * h)
    system = dict(
        g_const=np.zeros((nu, nu)),
        g_coef=np.zeros((m, 0)),
        g_basis=np.zeros((0, nu, nu)),
        k_const=np.zeros((nu, nu)),
        k_coef=np.where(np.arange(m) >= 3, kval, 0.0)[:, None],
        k_basis=np.eye(nu)[None],
        r=np.ones((m, nu)),
        h=np.full(m, h),
    )
    slot = np.arange(m, dtype=np.int64)
    want = _run_single(step_kernel.generalized_alpha_steps, system, params, np.zeros(6), slot, m)
    got = _run_single(_compiled_loops.generalized_alpha_steps, system, params, np.zeros(6), slot, m)
    assert got[0] == want[0] == 3
    np.testing.assert_array_equal(got[2], want[2])  # steps 0-2 written, the rest untouched
    np.testing.assert_array_equal(got[1], want[1])


# -------------------------------------------------------------- the batched loop
def _random_bases(rng, nu: int, coupled: bool) -> sweep_kernel.FrameBases:
    """Frame bases of ν modes; ``coupled=False``: two groups of modes never coupled (the
    fill pattern then has zeros)."""
    block = np.ones((nu, nu))
    if not coupled:
        group = np.arange(nu) % 2
        block = (group[:, None] == group[None, :]).astype(float)
    g_frame = 0.3 * rng.standard_normal((3, nu, nu)) * block
    g_frame = g_frame - g_frame.transpose(0, 2, 1)  # skew, as the spin part of G
    k_frame = 0.2 * rng.standard_normal((12, nu, nu)) * block
    k_frame[rng.random(12) < 0.25] = 0.0  # a few monomials without a basis
    return sweep_kernel.FrameBases(
        g_frame=np.ascontiguousarray(g_frame),
        k_const=np.diag(rng.uniform(1.0, 300.0, nu)),
        k_frame=np.ascontiguousarray(k_frame),
        r_frame=rng.standard_normal((12, nu)),
    )


def _batched_inputs(rng, nu: int, nb: int, m: int, *, spin: bool, spinning: bool, coupled: bool):
    """Every argument of ``batched_frame_steps`` but x, out, flags and bounds."""
    bases = _random_bases(rng, nu, coupled)
    if spin:
        times = np.cumsum(np.full(m, 0.004)) - 0.002
        motions = [
            SpinUp(axis=rng.standard_normal(3), final_rate=rng.uniform(-5.0, 5.0), rise_time=rt)
            for rt in rng.choice([0.1, 0.25], size=nb)
        ]
        frames = np.zeros((1, 9, nb))
        spin_rows, spin_group, spin_phase = sweep_kernel.spin_up_tables(motions, times)
        excited = np.r_[np.zeros(3, dtype=bool), np.ones(6, dtype=bool)]
    else:
        frames = 0.5 * rng.standard_normal((m, 9, nb))
        if not spinning:  # ω = 0 throughout: no G rates (ng = 0)
            frames[:, 6:9] = 0.0
        spin_rows = np.zeros((0, 5))
        spin_group = np.zeros(nb, dtype=np.int64)
        spin_phase = np.zeros((1, 3, 1))
        excited = np.any(frames != 0.0, axis=(0, 2))
    g_on, k_on, r_on = sweep_kernel.active_monomials(bases, excited)
    assert (g_on.size > 0) == (spin or spinning)
    pattern = sweep_kernel.fill_pattern(bases, g_on, k_on)
    assert (0 in pattern) == (not coupled)
    return dict(
        g_diag=np.abs(rng.standard_normal((nu, nb))) * 0.2,
        g_frame=bases.g_frame,
        k_const=bases.k_const,
        k_frame=bases.k_frame,
        r_frame=bases.r_frame,
        g_on=g_on,
        k_on=k_on,
        r_on=r_on,
        pattern=pattern,
        frames=frames,
        spin=spin_rows,
        spin_group=spin_group,
        spin_phase=spin_phase,
        h=np.full(m, 0.004),
        params=_params(0.9),
    )


def _run_batched(function, inputs: dict, x0, slot, rows: int, *, reach, star, norm):
    nu, nb = inputs["k_const"].shape[0], x0.shape[1]
    x = np.array(x0, dtype=float)
    out = np.full((nb, rows, nu), -7.0)
    flags = np.zeros(nb, dtype=np.int64)
    bounds = np.full((nb, rows, 3), -7.0)
    function(*inputs.values(), x, slot, out, flags, reach, star, norm, bounds)
    return x, out, flags, bounds


def _bounds_of(rng, nu):
    return dict(reach=rng.uniform(0.5, 2.0, nu), star=rng.standard_normal((3, nu)), norm=float(nu))


@needs_c
@pytest.mark.parametrize(
    ("spin", "spinning", "coupled"),
    [
        (True, True, True),  # spin rows: the loop forms Eq. 1
        (True, True, False),  # and a fill pattern with zeros
        (False, True, True),  # the frames table, ω ≠ 0 (ng > 0)
        (False, False, True),  # ω = 0 throughout: ng = 0, L and the balance need K only
        (False, False, False),
    ],
)
def test_c_batched_loop_equals_its_python_source(spin, spinning, coupled):
    rng = np.random.default_rng(7)
    nu, nb, m = 6, 5, 60
    inputs = _batched_inputs(rng, nu, nb, m, spin=spin, spinning=spinning, coupled=coupled)
    x0 = 0.01 * rng.standard_normal((3 * nu, nb))
    slot = np.where(np.arange(m) % 4 == 1, np.arange(m) // 4, -1).astype(np.int64)
    rows = int(slot.max()) + 2
    limits = _bounds_of(rng, nu)
    want = _run_batched(sweep_kernel.batched_frame_steps, inputs, x0, slot, rows, **limits)
    got = _run_batched(_compiled_loops.batched_frame_steps, inputs, x0, slot, rows, **limits)
    assert np.abs(want[1][:, :-1]).max() > 0 and not want[2].any()
    for a, b in zip(got, want, strict=True):
        _close(a, b)
    assert np.all(got[1][:, -1] == -7.0) and np.all(got[3][:, -1] == -7.0)  # unkept row


@needs_c
def test_c_batched_loop_flags_a_tiny_pivot_and_bounds_a_non_finite_state():
    # scene 1 at rest with a damping that cancels L's first pivot to round-off: flagged;
    # scene 2 starts from a NaN coordinate: its upper bound is inf and "finite" 0.0
    rng = np.random.default_rng(11)
    nu, nb, m = 4, 3, 20
    inputs = _batched_inputs(rng, nu, nb, m, spin=False, spinning=True, coupled=True)
    inputs["frames"][:, :, 1] = 0.0
    am, af, gamma, beta = inputs["params"]
    h = inputs["h"][0]
    lg, lk = (1.0 - af) * gamma * h, (1.0 - af) * beta * h * h
    inputs["g_diag"][0, 1] = -((1.0 - am) + lk * inputs["k_const"][0, 0]) / lg
    x0 = 0.01 * rng.standard_normal((3 * nu, nb))
    x0[:, 1] = 0.0
    x0[2, 2] = np.nan
    slot = np.arange(m, dtype=np.int64)
    limits = _bounds_of(rng, nu)
    with np.errstate(all="ignore"):  # the flagged scene divides by its round-off pivot
        want = _run_batched(sweep_kernel.batched_frame_steps, inputs, x0, slot, m, **limits)
    got = _run_batched(_compiled_loops.batched_frame_steps, inputs, x0, slot, m, **limits)
    np.testing.assert_array_equal(want[2], [0, 1, 0])
    np.testing.assert_array_equal(got[2], want[2])
    assert np.all(want[3][2, :, 0] == np.inf) and np.all(want[3][2, :, 2] == 0.0)
    for s in (0, 2):  # the healthy scene to round-off, the NaN one NaN where the source is
        _close(got[0][:, s], want[0][:, s])
        _close(got[1][s], want[1][s])
        _close(got[3][s], want[3][s])


# ------------------------------------------------------------- bad arguments
def _single_args(nu=3, m=5):
    system = _random_system(np.random.default_rng(0), nu, m)
    slot = np.arange(m, dtype=np.int64)
    return [*system.values(), _params(0.9), np.zeros(3 * nu), slot, np.zeros((m, 3 * nu))]


_SINGLE_NAMES = [
    "g_const", "g_coef", "g_basis", "k_const", "k_coef", "k_basis",
    "r", "h", "params", "x", "slot", "out",
]  # fmt: skip


@needs_c
@pytest.mark.parametrize(
    ("name", "bad", "error", "words"),
    [
        ("h", lambda a: a.astype(np.float32), TypeError, "must be float64"),
        ("slot", lambda a: a.astype(np.int32), TypeError, "must be int64"),
        ("k_coef", lambda a: list(a), TypeError, "must be a float64 array"),
        ("x", lambda a: np.zeros(2 * a.shape[0])[::2], ValueError, "C-contiguous"),
        ("g_basis", lambda a: np.ascontiguousarray(a).transpose(0, 2, 1), ValueError, "contig"),
        ("r", lambda a: a[:, :-1].copy(), ValueError, "must have shape (m, nu)"),
        ("params", lambda a: a[:3].copy(), ValueError, "must have shape (4,)"),
        ("g_const", lambda a: a[0].copy(), ValueError, "must have 2 dimensions"),
        ("slot", lambda a: a + 3, ValueError, "outside [-1, 5)"),
        ("out", lambda a: np.frombuffer(a.tobytes()).reshape(a.shape), ValueError, "writable"),
    ],
)
def test_c_single_scene_loop_names_a_bad_argument(name, bad, error, words):
    args = _single_args()
    i = _SINGLE_NAMES.index(name)
    args[i] = bad(args[i])
    with pytest.raises(error) as info:
        _compiled_loops.generalized_alpha_steps(*args)
    message = str(info.value)
    assert "\n" not in message and f"'{name}'" in message and words in message, message
    assert message.startswith("generalized_alpha_steps: ")


@needs_c
def test_c_loops_refuse_a_written_array_sharing_memory():
    # the loops read their inputs while writing x and out: overlapping buffers are refused
    args = _single_args()
    args[9] = args[11][0]  # x: a row of out
    with pytest.raises(ValueError, match=r"^generalized_alpha_steps: argument 'x' shares memory"):
        _compiled_loops.generalized_alpha_steps(*args)
    assert _compiled_loops.generalized_alpha_steps(*_single_args()) == -1  # copies: runs


@needs_c
def test_c_batched_loop_names_a_bad_argument():
    rng = np.random.default_rng(1)
    nu, nb, m = 3, 2, 4
    inputs = _batched_inputs(rng, nu, nb, m, spin=True, spinning=True, coupled=True)
    x = np.zeros((3 * nu, nb))
    slot = np.arange(m, dtype=np.int64)
    tail = [np.zeros((nb, m, nu)), np.zeros(nb, dtype=np.int64)]
    limits = _bounds_of(rng, nu)
    end = [limits["reach"], limits["star"], limits["norm"], np.zeros((nb, m, 3))]
    good = [*inputs.values(), x, slot, *tail, *end]
    _compiled_loops.batched_frame_steps(*good)  # as given: runs
    names = [*inputs, "x", "slot", "out", "flags", "reach", "star", "norm", "bounds"]
    cases = [
        ("spin_group", np.array([0, 5], dtype=np.int64), ValueError, "a row of spin_phase"),
        ("k_on", np.array([12], dtype=np.int64), ValueError, "outside [0, 12)"),
        ("g_on", np.array([3], dtype=np.int64), ValueError, "outside [0, 3)"),
        ("flags", np.zeros(nb, dtype=bool), TypeError, "must be int64"),
        ("star", np.zeros((nu, 3)).T, ValueError, "C-contiguous"),
        ("bounds", np.zeros((nb, m, 2)), ValueError, "must have shape (B, rows, 3)"),
        ("spin_phase", inputs["spin_phase"][:, :, :-1].copy(), ValueError, "(G, 3, m)"),
        ("norm", "1.0", TypeError, "must be a float"),
        ("x", np.zeros((3 * nu + 1, nb)), ValueError, "must have shape (3 nu, B)"),
    ]
    for name, value, error, words in cases:
        args = list(good)
        args[names.index(name)] = value
        with pytest.raises(error) as info:
            _compiled_loops.batched_frame_steps(*args)
        message = str(info.value)
        assert "\n" not in message and f"'{name}'" in message and words in message, message
    # the frames table is read (and checked) only where spin has no rows
    args = list(good)
    args[names.index("spin")] = np.zeros((0, 5))
    with pytest.raises(ValueError, match=r"'frames' must have shape \(m, 9, B\)"):
        _compiled_loops.batched_frame_steps(*args)
    with pytest.raises(TypeError, match="takes exactly 23 positional arguments"):
        _compiled_loops.batched_frame_steps(*good[:-1])


# ------------------------------------------------------------------ selection
def _beam():
    return beam_reference.cantilever(
        n_elements=8, n_modes_per_plane=2, ei_chord=1.0, ei_flap=2.0
    ).model


@needs_c
@pytest.mark.parametrize("motion_stiffness", [True, False])
def test_auto_runs_the_c_loop_and_equals_numpy(monkeypatch, motion_stiffness):
    # a short run (far below numba's break-even): "auto" takes the C loop all the same
    monkeypatch.delenv(step_kernel.DISABLE_COMPILED_ENV, raising=False)
    monkeypatch.setattr(step_kernel, "_C_LOOPS", [])
    assert step_kernel.compiled_loop() == "c"
    assert step_kernel.compiled_steps() is _compiled_loops.generalized_alpha_steps
    assert sweep_kernel.compiled_batched_loop() == "c"
    assert sweep_kernel.compiled_batched_steps() is _compiled_loops.batched_frame_steps
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.5 * model.omega[0], rise_time=10.0)
    kw = dict(dt=0.01, output_interval=0.05, motion_stiffness=motion_stiffness)
    auto = simulate_prescribed(model, motion, 15.0, **kw)
    assert auto.info["kernel"] == "c"
    forced = simulate_prescribed(model, motion, 15.0, kernel="c", **kw)
    assert forced.info["kernel"] == "c"
    numpy_path = simulate_prescribed(model, motion, 15.0, kernel="numpy", **kw)
    assert numpy_path.info["kernel"] == "numpy"
    _compare(auto, numpy_path)
    np.testing.assert_array_equal(forced.q, auto.q)
    assert TOL == 1e-10


@needs_c
def test_c_loop_singular_step_and_chunks_through_the_integrator(monkeypatch):
    # the integrator names the singular step's time from the C loop's return code, and a
    # run over many kernel calls (chunks of 7 steps) equals one call
    from .test_step_kernel import _singular_terms, _system_terms

    h = 0.5
    times = np.arange(0.0, 3.0 + h / 2, h)
    with pytest.raises(np.linalg.LinAlgError, match="singular step matrix at t = 1$"):
        integrators.generalized_alpha(
            _singular_terms(h), times, np.zeros(2), np.zeros(2), 1.0, kernel="c"
        )
    model = _beam()
    system_terms = _system_terms(model, SpinUp(axis=[0, 0, 1], final_rate=2.0, rise_time=0.3))
    times = np.linspace(0.0, 0.5, 101)
    keep = np.arange(0, 101, 3)
    q0, v0 = np.full(4, 0.01), np.zeros(4)
    args = (system_terms, times, q0, v0, 0.9)
    python = integrators._combined_compiled(step_kernel.generalized_alpha_steps, *args, keep)
    monkeypatch.setattr(integrators, "_KERNEL_CHUNK", 7)
    report: dict = {}
    chunked = integrators.generalized_alpha(*args, keep=keep, kernel="c", report=report)
    assert report["kernel"] == "c"
    for a, b in zip(chunked, python, strict=True):
        _close(a, b)


def test_no_compiled_env_falls_back(monkeypatch):
    # FLEXBODY_NO_COMPILED: "auto" runs numba (where it is warm or pays) or numpy, and
    # kernel="c" is a clear error (a SceneError for the command, a RuntimeError too)
    monkeypatch.setenv(step_kernel.DISABLE_COMPILED_ENV, "1")
    monkeypatch.setattr(step_kernel, "_C_LOOPS", [])
    assert step_kernel.c_steps() is None and step_kernel.compiled_loop() != "c"
    assert sweep_kernel.compiled_batched_loop() != "c"
    model = _beam()
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0)
    fallback = simulate_prescribed(model, motion, 1.0, dt=0.01)
    assert fallback.info["kernel"] in ("numba", "numpy")
    monkeypatch.setenv(step_kernel.DISABLE_ENV, "1")
    numpy_only = simulate_prescribed(model, motion, 1.0, dt=0.01)
    assert numpy_only.info["kernel"] == "numpy"
    assert step_kernel.compiled_loop() is None and step_kernel.compiled_steps() is None
    _compare(fallback, numpy_only)
    for call in (
        lambda: simulate_prescribed(model, motion, 1.0, dt=0.01, kernel="c"),
        lambda: integrators.generalized_alpha(
            lambda t: None, np.linspace(0, 1, 3), np.zeros(4), np.zeros(4), kernel="c"
        ),
    ):
        with pytest.raises(integrators.KernelUnavailableError) as info:
            call()
        assert isinstance(info.value, RuntimeError) and isinstance(info.value, SceneError)
        assert "pip install -e ." in str(info.value) and "FLEXBODY_NO_COMPILED" in str(info.value)


def test_an_unbuilt_extension_resolves_to_none(monkeypatch):
    # the module not importable (no C compiler at install time): None, once, no error
    monkeypatch.delenv(step_kernel.DISABLE_COMPILED_ENV, raising=False)
    import flexbody.dynamics

    monkeypatch.setitem(sys.modules, "flexbody.dynamics._compiled_loops", None)
    monkeypatch.delattr(flexbody.dynamics, "_compiled_loops", raising=False)
    monkeypatch.setattr(step_kernel, "_C_LOOPS", [])
    assert step_kernel.c_loops() is None and step_kernel.c_steps() is None
    assert step_kernel._C_LOOPS == [None]
    assert step_kernel.compiled_loop() in ("numba", None)


@needs_c
def test_a_short_run_with_the_c_loop_never_imports_numba():
    # the point of the C loop: a whole short process pays no numba start-up
    from .test_step_kernel import _ONE_MODE_MODEL

    code = (
        "import os, sys\n"
        "os.environ.pop('FLEXBODY_NO_COMPILED', None)\n"
        "os.environ.pop('FLEXBODY_NO_NUMBA', None)\n"
        "import numpy as np\n"
        "import flexbody.dynamics as dynamics\n"
        "from flexbody.dynamics.simulate import simulate_prescribed\n"
        "from flexbody.dynamics import integrators\n"
        "integrators.COMPILED_MIN_WORK = 1\n"  # numba would be wanted, were C not there
        + _ONE_MODE_MODEL
        + "r = simulate_prescribed(m, dynamics.SpinUp([0, 0, 1], 1.0, 1.0), 1.0, dt=0.1)\n"
        "assert r.info['kernel'] == 'c', r.info\n"
        "assert 'numba' not in sys.modules\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
