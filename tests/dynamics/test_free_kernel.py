"""The free-motion step loop: compiled kernel, plain-Python kernel and numpy loop agree.

``simulate_free(path="fast")`` runs the implicit midpoint rule with the attitude of B
carried along, compiled with numba (``flexbody/dynamics/free_kernel.py``) where it pays
and on numpy otherwise (``free_motion.integrate_midpoint_numpy``).  They are two
implementations of one scheme — same Newton, same tolerance (1e-12 of max(1, |w|)), same
factorization reuse — so they agree to round-off: tolerance 1e-10 of each history's
peak (measured 2e-14 … 4e-14 over 1500 steps; a wrong sign or a missing term shows as
O(h) = 1e-3 or more).  The kernel's code also runs as plain Python on a few steps, so
its algorithm is checked on a machine without numba.  Both are checked against the
reference path (simplified Newton with a finite-difference Jacobian on the speeds,
attitude by ``cayley_attitude`` afterwards: an independent implementation) to 1e-8 of
peak (the two converge each step to 1e-12 from different Newton iterations).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flexbody.dynamics import equations as eqs
from flexbody.dynamics import free_kernel
from flexbody.dynamics import free_motion as fm
from flexbody.dynamics.hub import HubLoad, Pulse
from flexbody.dynamics.integrators import cayley_position
from flexbody.dynamics.motion import TabulatedMotion
from flexbody.dynamics.simulate import simulate_free

from ..reference_models import beam_reference

needs_numba = pytest.mark.skipif(
    free_kernel.compiled_kernel() is None, reason="numba not installed (optional)"
)


def _hub_beam(n_modes_per_plane=2):
    fe = beam_reference.cantilever(
        n_elements=8, n_modes_per_plane=n_modes_per_plane, ei_chord=1.0, ei_flap=2.0
    )
    m = fe.model
    return dataclasses.replace(m, mass=m.mass + 0.5, inertia=m.inertia + 0.05 * np.eye(3))


_LOADS = (
    HubLoad("torque", "B", Pulse(0.3, 1.0, np.array([0.0, 0.0, 1.0])), np.zeros(3)),
    HubLoad("force", "N", Pulse(0.2, 0.7, np.array([0.0, 1.0, 0.0])), np.array([0.2, 0.1, 0.0])),
    HubLoad("torque", "N", Pulse(0.05, 0.5, np.array([1.0, 0.0, 0.0])), np.zeros(3)),
)
_SPIN = TabulatedMotion(
    time=np.array([0.0, 0.5, 1.0, 2.0]),
    velocity=np.zeros((4, 3)),
    angular_velocity=np.array([[0, 0, 0.0], [0, 0, 0.4], [0, 0, 1.0], [0, 0, 1.0]]),
)
_CASES = {
    "free, loads in B and N": dict(prescribed_axes=(), loads=_LOADS),
    "pinned, loads": dict(prescribed_axes=("v1", "v2", "v3"), loads=_LOADS),
    "pinned, spin driven by a table": dict(
        prescribed_axes=("v1", "v2", "v3", "w3"), prescribed_motion=_SPIN, loads=_LOADS[1:2]
    ),
}


def _run(model, kernel, case, t_end=1.5, dt=2e-3, path="fast"):
    return simulate_free(
        model,
        t_end,
        initial_speeds=[0.01, 0.0, 0.0, 0.1, 0.05, 0.8],
        q0=0.01 * np.ones(model.n_modes),
        dt=dt,
        kernel=kernel,
        path=path,
        **_CASES[case],
    )


def _assert_same(a, b, tol):
    for field in ("q", "qdot", "speeds", "attitude", "position", "hub_force", "hub_torque"):
        x, y = getattr(a, field), getattr(b, field)
        scale = max(float(np.max(np.abs(y))), 1e-300)
        assert np.max(np.abs(x - y)) <= tol * scale, field


@needs_numba
@pytest.mark.parametrize("case", list(_CASES))
def test_compiled_kernel_equals_numpy_loop(case):
    model = _hub_beam()
    compiled = _run(model, "numba", case)
    numpy = _run(model, "numpy", case)
    assert compiled.info["kernel"] == "numba" and numpy.info["kernel"] == "numpy"
    _assert_same(compiled, numpy, 1e-10)
    # the bookkeeping, relative to the sizes it is made of (the balance is a difference
    # of energies, an impulse is measured against the momentum it changes)
    scales = {
        "balance": np.max(numpy.energy["kinetic"]),
        "work_hub": np.max(numpy.energy["kinetic"]),
        "impulse_N2": np.max(np.abs(numpy.energy["linear_momentum_N2"])),
        "angular_impulse_N3": np.max(np.abs(numpy.energy["angular_momentum_N3"])),
    }
    for key, scale in scales.items():
        assert np.max(np.abs(compiled.energy[key] - numpy.energy[key])) <= 1e-9 * scale, key


@pytest.mark.parametrize("case", list(_CASES))
def test_kernel_code_as_plain_python_equals_numpy_loop(case):
    # the kernel's algorithm without numba: 12 steps of the same loop in plain Python
    model = _hub_beam(1)
    kw = dict(initial_speeds=[0.01, 0.0, 0.0, 0.1, 0.05, 0.8], q0=0.01 * np.ones(model.n_modes))
    kw.update(_CASES[case])
    problem = fm.FreeMotionProblem(
        terms=eqs.body_terms(model),
        axes=tuple(["v1", "v2", "v3", "w1", "w2", "w3"].index(a) for a in kw["prescribed_axes"]),
        held=np.zeros(len(kw["prescribed_axes"])),
        prescribed_motion=kw.get("prescribed_motion"),
        loads=kw["loads"],
    )
    times = np.linspace(0.0, 0.024, 13)
    u0 = np.concatenate([kw["initial_speeds"], np.zeros(model.n_modes)])
    if problem.axes and problem.prescribed_motion is not None:
        u0[list(problem.axes)] = fm.prescribed_speeds(problem, 0.0)[0]
    w0 = np.concatenate([kw["q0"], u0])
    att0 = np.array([1.0, 0.0, 0.0, 0.0])
    schedule = fm.midpoint_schedule(problem, times)
    from flexbody.dynamics.free_polynomial import polynomial_equations

    poly = polynomial_equations(problem.terms)
    x0 = np.array([0.3, -0.2, 0.1])
    w_k, att_k, pos_k, acc_k, nfev_k, _ = free_kernel.run_compiled(
        problem, poly, schedule, w0, att0, x0, function=free_kernel.free_midpoint_steps
    )
    w_n, att_n, nfev_n, _ = fm.integrate_midpoint_numpy(problem, schedule, w0, att0, poly=poly)
    assert np.max(np.abs(w_k - w_n)) <= 1e-10 * np.max(np.abs(w_n))
    assert np.max(np.abs(att_k - att_n)) <= 1e-12
    assert nfev_k == nfev_n  # the same iterations, step by step
    # position and bookkeeping in the loop = the batched ones after it
    speeds = fm.speeds_with_prescribed(problem, times, w_n[:, problem.layout.u])
    pos_n = cayley_position(times, x0, att_n, speeds[:, 0:3], speeds[:, 3:6])
    acc_n = fm.balance_history(problem, times, w_n, att_n, pos_n)
    assert np.max(np.abs(pos_k - pos_n)) <= 1e-12
    assert np.max(np.abs(acc_k - acc_n)) <= 1e-9 * np.max(np.abs(acc_n))


@pytest.mark.parametrize("case", ["pinned, loads", "pinned, spin driven by a table"])
def test_fast_path_equals_reference_path_with_body_loads(case):
    # the reference path (simplified Newton, difference Jacobian, no attitude in the
    # step) takes loads in B's axes only: the N-axis force is dropped for this check
    model = _hub_beam(1)
    body_only = {**_CASES[case], "loads": tuple(x for x in _CASES[case]["loads"] if x.frame == "B")}
    kw = dict(
        initial_speeds=[0.01, 0.0, 0.0, 0.1, 0.05, 0.8], q0=0.01 * np.ones(model.n_modes), dt=4e-3
    )
    fast = simulate_free(model, 0.6, **kw, **body_only)
    ref = simulate_free(model, 0.6, path="reference", **kw, **body_only)
    _assert_same(fast, ref, 1e-8)


def test_reference_path_refuses_loads_in_n_axes():
    from flexbody.core.errors import SceneError

    with pytest.raises(SceneError, match="N's axes need the attitude"):
        _run(_hub_beam(1), "auto", "free, loads in B and N", t_end=0.1, path="reference")


def test_the_prescribed_c_loop_is_refused_for_free_motion():
    from flexbody.core.errors import SceneError

    with pytest.raises(SceneError, match="kernel='c' is the prescribed-motion step loop"):
        _run(_hub_beam(1), "c", "free, loads in B and N", t_end=0.1)


def test_auto_uses_numpy_for_short_cold_runs(monkeypatch):
    monkeypatch.setattr(free_kernel, "_WARM", [])
    assert not free_kernel.use_compiled("auto", free_kernel.COMPILED_MIN_STEPS - 1)
    assert not free_kernel.use_compiled("numpy", 10**6)
    monkeypatch.setenv("FLEXBODY_NO_NUMBA", "1")
    assert not free_kernel.use_compiled("auto", 10**6)
