"""Free motion: conservation laws and consistency with prescribed motion."""

import dataclasses

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from flexbody.core.errors import SceneError
from flexbody.core.model import FlexibleBodyModel
from flexbody.dynamics.motion import SpinUp
from flexbody.dynamics.simulate import simulate_free, simulate_prescribed

from ..reference_models import beam_reference


def _free_beam(n_modes_per_plane):
    """Cantilever FE plus a rigid hub at O (mass 0.5, inertia 0.05 U), so the
    free body has inertia about its axis (the line beam has none)."""
    fe = beam_reference.cantilever(
        n_elements=6, n_modes_per_plane=n_modes_per_plane, ei_chord=1.0, ei_flap=2.0
    )
    m = fe.model
    return dataclasses.replace(m, mass=m.mass + 0.5, inertia=m.inertia + 0.05 * np.eye(3))


def _vec(energy, name):
    return np.stack([energy[f"{name}{i}"] for i in (1, 2, 3)], axis=1)


def _rigid_model(first_moment=(0.0, 0.0, 0.0)):
    # one mode that couples to nothing: q stays 0, the body is rigid
    return FlexibleBodyModel.from_arrays(
        omega=[10.0],
        mass=2.0,
        first_moment=first_moment,
        inertia=np.diag([3.0, 2.0, 1.0]),
        modal_momentum=np.zeros((1, 3)),
        modal_first_moment=np.zeros((1, 3, 3)),
        modal_second_moment=np.zeros((1, 1, 3, 3)),
        motion_stiffness=np.zeros((21, 1, 1)),
    )


def test_rigid_body_conserves_momentum_and_energy():
    # Spin about the minor axis (J3 = 1 < 2 < 3: stable) with a small nutation,
    # O off the mass centre and moving, 100 spin periods. Exact invariants of
    # torque-free motion: H (in N, about N's origin) and T. Tolerance 1e-8
    # relative (the brief): the implicit midpoint rule with the Cayley
    # attitude/position update conserves both to Newton tolerance (~1e-11)
    # even at 10 steps per period.
    spin = 2.0 * np.pi
    u0 = [0.1, 0.2, -0.1, 0.05, 0.03, spin]
    res = simulate_free(
        _rigid_model((0.3, -0.2, 0.1)), 100.0, initial_speeds=u0, dt=0.1, output_interval=1.0
    )
    h = _vec(res.energy, "angular_momentum_N")
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-8 * np.linalg.norm(h[0])
    t = res.energy["kinetic"]
    assert np.max(np.abs(t / t[0] - 1.0)) < 1e-8
    assert np.max(np.abs(res.q)) == 0.0
    np.testing.assert_allclose(np.linalg.norm(res.attitude, axis=1), 1.0, atol=1e-12)


def test_flexible_free_body_conserves_momentum_and_energy():
    # Free-floating beam (2 modes per plane), spinning and nutating with modal
    # motion, no damping: H_N, P_N and T + V are exact invariants of the
    # (Lagrangian) equations; DOP853 at rtol 1e-10 over 5 s keeps them to
    # < 1e-7 relative.
    model = _free_beam(2)
    qd0 = 0.05 * np.ones(model.n_modes)
    res = simulate_free(
        model,
        5.0,
        initial_speeds=[0.01, 0.02, 0.0, 0.1, 0.2, 2.0],
        qdot0=qd0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        dt=0.1,
    )
    h = _vec(res.energy, "angular_momentum_N")
    p = _vec(res.energy, "linear_momentum_N")
    assert np.max(np.abs(res.q)) > 1e-3  # the body really deforms
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-7 * np.linalg.norm(h[0])
    assert np.max(np.linalg.norm(p - p[0], axis=1)) < 1e-7 * np.linalg.norm(p[0])
    e = res.energy["kinetic"] + res.energy["strain"]
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-7


def test_flexible_free_body_implicit_midpoint_energy():
    # Same body with the fixed-step implicit midpoint rule: T + V is conserved
    # to O(h²) without drift; 1e-4 relative at 40 steps per shortest period.
    res = simulate_free(
        _free_beam(1),
        5.0,
        initial_speeds=[0, 0, 0, 0.1, 0.2, 2.0],
        qdot0=[0.05, 0.05],
        dt=0.02,
        output_interval=0.1,
    )
    e = res.energy["kinetic"] + res.energy["strain"]
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-4
    h = _vec(res.energy, "angular_momentum_N")
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-4 * np.linalg.norm(h[0])


def test_prescribed_motion_replayed_as_free_motion_with_hub_loads():
    # Spin-up of a pinned beam (prescribed), then the same body free with the
    # measured hub force and torque applied as external loads (cubic splines
    # on a 0.01 s grid: interpolation error ~ h⁴ q'''' ≪ 1e-5 of the peak).
    # The free run must reproduce q(t): tolerance 1e-4 of max|q|.
    model = _free_beam(1)
    motion = SpinUp(axis=[0, 0, 1], final_rate=2.0, rise_time=3.0)
    opts = dict(method="DOP853", rtol=1e-10, atol=1e-12, dt=0.01)
    ref = simulate_prescribed(model, motion, 4.0, **opts)
    force = CubicSpline(ref.t, ref.hub_force, axis=0)
    torque = CubicSpline(ref.t, ref.hub_torque, axis=0)
    free = simulate_free(
        model, 4.0, initial_speeds=np.zeros(6), external_force=force, external_torque=torque, **opts
    )
    scale = np.max(np.abs(ref.q))
    assert np.max(np.abs(free.q - ref.q)) < 1e-4 * scale
    np.testing.assert_allclose(free.speeds[-1, 5], 2.0, atol=1e-4)


def test_all_axes_prescribed_equals_prescribed_motion():
    # simulate_free with all six rigid speeds prescribed is the prescribed
    # problem: same q(t) and hub loads to integration tolerance (1e-6 rel).
    fe = beam_reference.cantilever(n_elements=6, n_modes_per_plane=1, ei_chord=1.0, ei_flap=2.0)
    motion = SpinUp(axis=[0, 0, 1], final_rate=2.0, rise_time=3.0)
    opts = dict(method="DOP853", rtol=1e-10, atol=1e-12, dt=0.05)
    ref = simulate_prescribed(fe.model, motion, 4.0, **opts)
    free = simulate_free(
        fe.model,
        4.0,
        initial_speeds=np.zeros(6),
        prescribed_axes=range(6),
        prescribed_motion=motion,
        **opts,
    )
    np.testing.assert_allclose(free.q, ref.q, atol=1e-6 * np.max(np.abs(ref.q)))
    np.testing.assert_allclose(
        free.hub_torque, ref.hub_torque, atol=1e-6 * np.max(np.abs(ref.hub_torque))
    )


def test_input_validation():
    model = _rigid_model()
    with pytest.raises(SceneError, match="t_end"):
        simulate_free(model, -1.0, initial_speeds=np.zeros(6))
    with pytest.raises(SceneError, match="method"):
        simulate_free(model, 1.0, initial_speeds=np.zeros(6), method="euler")
    with pytest.raises(SceneError, match="dt"):
        simulate_free(model, 1.0, initial_speeds=np.zeros(6), dt=0.0)
    with pytest.raises(SceneError, match="initial_speeds"):
        simulate_free(model, 1.0, initial_speeds=np.zeros(5))
    with pytest.raises(SceneError, match="prescribed axis"):
        simulate_free(model, 1.0, initial_speeds=np.zeros(6), prescribed_axes=["w9"])
    motion = SpinUp(axis=[0, 0, 1], final_rate=1.0, rise_time=1.0)
    with pytest.raises(SceneError, match="t_end"):
        simulate_prescribed(model, motion, float("nan"))
    with pytest.raises(SceneError, match="method"):
        simulate_prescribed(model, motion, 1.0, method="RK4")
    with pytest.raises(SceneError, match="rho_inf"):
        simulate_prescribed(model, motion, 1.0, rho_inf=1.5)
    with pytest.raises(SceneError, match="motion"):
        simulate_prescribed(model, object(), 1.0)


@pytest.mark.parametrize("variant", ["reference", "fast, analytic Jacobian", "fast, differences"])
def test_implicit_midpoint_is_the_cayley_map_on_a_linear_system(variant):
    # On ẏ = A y the implicit midpoint rule is exactly y_{n+1} = (U − hA/2)⁻¹(U + hA/2) y_n
    # (the Cayley transform of hA). Both paths of the one entry solve each step by Newton
    # to 1e-12 · max(1, |y|); over 200 steps of a damped, gyroscopically coupled 4-state
    # system the states must match the map to 1e-10 of their size (a wrong midpoint
    # weight, say explicit or implicit Euler, is off by O(h) = 1e-2).
    from flexbody.dynamics.integrators import implicit_midpoint

    a = np.array(
        [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [-4.0, 0.5, -0.1, 0.8], [0.3, -9.0, -0.8, 0.0]]
    )
    h, n = 0.05, 200
    times = np.arange(n + 1) * h
    y0 = np.array([1.0, -0.5, 0.2, 0.0])
    step = np.linalg.solve(np.eye(4) - 0.5 * h * a, np.eye(4) + 0.5 * h * a)
    expect = [y0]
    for _ in range(n):
        expect.append(step @ expect[-1])
    fun = lambda t, y: a @ y  # noqa: E731
    path = variant.split(",")[0]
    jacobian = (lambda t, y: a) if variant == "fast, analytic Jacobian" else None  # noqa: E731
    y, nfev, njev = implicit_midpoint(fun, times, y0, jacobian=jacobian, path=path)
    assert np.max(np.abs(y - np.array(expect))) <= 1e-10 * np.max(np.abs(expect))
    assert nfev > n and njev >= 1
    with pytest.raises(ValueError, match="path must be one of"):
        implicit_midpoint(fun, times, y0, path="gpu")


def test_loose_adaptive_tolerances_of_a_free_run_are_said():
    """The free beam above with RK45 at atol 1e-3 (7 % of its largest modal coordinate,
    0.0136): T + V, an exact invariant of the equations (the reference), drifts by more
    than 1e-3 (1.2 % measured) and the run says the tolerance is loose; at the default
    atol it keeps T + V to 1e-6 (5e-9 measured) and says nothing."""
    import warnings

    model = _free_beam(2)
    for atol, loose in ((1e-3, True), (1e-10, False)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = simulate_free(
                model,
                5.0,
                initial_speeds=[0.01, 0.02, 0.0, 0.1, 0.2, 2.0],
                qdot0=0.05 * np.ones(model.n_modes),
                method="RK45",
                atol=atol,
                dt=0.1,
            )
        said = [str(w.message) for w in caught if "exceed" in str(w.message)]
        e = res.energy["kinetic"] + res.energy["strain"]
        drift = float(np.max(np.abs(e / e[0] - 1.0)))
        if loose:
            assert drift > 1e-3 and len(said) == 1 and "atol 0.001 = " in said[0]
        else:
            assert drift < 1e-6 and not said
