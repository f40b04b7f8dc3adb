"""The co-rotational planar beam reference (planar_beam.py) against closed forms.

Checked before it is trusted as the Fig. 6 reference, on the Fig. 6 tube itself
(150 m, EI/ρA chosen for ω₀ = 0.0546 rad/s), 40 elements as in the Fig. 6 test:

* the element: exact tangent (finite differences) and stress-free rigid rotation;
* non-rotating cantilever frequencies vs Euler–Bernoulli ``(β_n L)² √(EI/ρAL⁴)``
  (lumped mass, error O(h²): 0.03 % … 0.23 % for modes 1–4 at 40 elements);
* slow steady spin: ``(ω² − ω₀²)/Ω² → K − 1`` with Southwell's ``K = 1.193``
  for the in-plane mode (centrifugal stiffening minus the ``Ω²`` softening);
* the Fig. 6 steady spin Ω = 0.06 rad/s (Ω/ω₀ = 1.1, where ``K`` has fallen to
  ≈ 1.18): the in-plane frequency vs the rotating-beam ODE
  ``EI w'''' − (N w')' − ρAΩ² w = ρAω² w``, ``N = ρAΩ²(L² − x²)/2``, solved
  independently here by shooting (the classic values 3.6817 and 4.1373 of the
  flapwise problem at λ = 1, 2 are reproduced as a check of the shooting);
* the time integrator: free vibration after a short spin pulse oscillates at the
  linearized frequency (period error O(h²) of HHT: 0.03 % at h = 1 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from . import planar_beam

LENGTH = 150.0
TUBE = dict(outer_diameter=0.0635, wall=0.00254, youngs_modulus=7.0837e11, density=2700.0)


@pytest.fixture(scope="module")
def pb():
    return planar_beam


@pytest.fixture(scope="module")
def tube(pb):
    return pb.PlanarBeam.tube(LENGTH, 40, **TUBE)


def rotating_beam_frequency(spin: float, *, in_plane: bool = True, guess: float = 3.5) -> float:
    """First nondimensional frequency ``ω/√(EI/ρAL⁴)`` of a spinning uniform cantilever.

    Shooting on ``w'''' = λ²[(1 − ξ²)/2 w']' + (λ² if in-plane) w + ω̄² w``
    (``ξ = x/L``, ``λ = Ω √(ρAL⁴/EI)``) from the clamp ``w = w' = 0``; the root in
    ``ω̄`` of the free-end determinant ``w''(1) = w'''(1) = 0`` (``N(L) = 0``).
    """
    lam2 = spin**2

    def end_conditions(wbar: float) -> float:
        def rhs(x, y):
            w, w1, w2, _ = y
            w4 = 0.5 * lam2 * (1 - x**2) * w2 - lam2 * x * w1 + (lam2 * in_plane + wbar**2) * w
            return [y[1], y[2], y[3], w4]

        ends = []
        for start in ([0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]):
            sol = solve_ivp(rhs, (0.0, 1.0), start, method="DOP853", rtol=1e-12, atol=1e-14)
            ends.append(sol.y[2:, -1])
        return float(np.linalg.det(np.array(ends)))

    grid = np.linspace(0.7 * guess, 1.6 * guess, 40)
    values = [end_conditions(w) for w in grid]
    for lo, hi, f_lo, f_hi in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if f_lo * f_hi < 0:
            return brentq(end_conditions, lo, hi, xtol=1e-13)
    raise AssertionError("no root bracketed")


def test_tangent_is_the_derivative_of_the_internal_force(pb):
    beam = pb.PlanarBeam(10.0, 5, axial_stiffness=50.0, bending_stiffness=2.0, mass_per_length=1.0)
    d = np.random.default_rng(1).normal(scale=0.5, size=beam.n_free)  # large rotations
    force, tangent = beam.internal_force(d)
    eps = 1e-6
    fd = np.column_stack(
        [
            (beam.internal_force(d + eps * e)[0] - beam.internal_force(d - eps * e)[0]) / (2 * eps)
            for e in np.eye(beam.n_free)
        ]
    )
    assert np.abs(fd - tangent).max() < 1e-7 * np.abs(tangent).max()
    assert np.allclose(tangent, tangent.T, atol=1e-12 * np.abs(tangent).max())  # conservative


def test_rigid_rotation_is_stress_free(pb):
    beam = pb.PlanarBeam(10.0, 5, axial_stiffness=50.0, bending_stiffness=2.0, mass_per_length=1.0)
    angle = 1.3
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    x = beam.reference_positions[1:]
    d = np.column_stack([x @ rot.T - x, np.full(len(x), angle)]).reshape(-1)
    force, _ = beam.internal_force(d)
    # Only the first element (against the unrotated clamp) is strained.
    assert np.abs(force[3:]).max() < 1e-12


def test_nonrotating_frequencies_are_euler_bernoulli(pb, tube):
    exact = pb.euler_bernoulli_roots(4) ** 2 * math.sqrt(
        tube.bending_stiffness / (tube.mass_per_length * LENGTH**4)
    )
    assert exact[0] == pytest.approx(0.0546, rel=1e-3)  # the Fig. 6 material
    fe = pb.small_vibration_frequencies(tube, 0.0)[:4]
    np.testing.assert_allclose(fe, exact, rtol=3e-3)
    coarse = pb.small_vibration_frequencies(pb.PlanarBeam.tube(LENGTH, 20, **TUBE), 0.0)[:4]
    ratio = (coarse / exact - 1) / (fe / exact - 1)
    np.testing.assert_allclose(ratio, 4.0, rtol=0.05)  # second-order convergence


def test_slow_spin_gives_southwell_coefficient(pb, tube):
    omega_0 = pb.small_vibration_frequencies(tube, 0.0)[0]
    spin = 0.1 * omega_0
    omega = pb.small_vibration_frequencies(tube, spin)[0]
    # In-plane: ω² = ω₀² + (K − 1) Ω², K = 1.193 (Southwell, first mode).
    assert (omega**2 - omega_0**2) / spin**2 == pytest.approx(1.193 - 1.0, abs=1.5e-3)


def test_shooting_reproduces_classic_flapwise_values():
    assert rotating_beam_frequency(1.0, in_plane=False) == pytest.approx(3.6817, abs=2e-4)
    assert rotating_beam_frequency(2.0, in_plane=False) == pytest.approx(4.1373, abs=2e-4)


def test_fig6_steady_spin_frequency_matches_rotating_beam_ode(pb, tube):
    spin = 0.06  # the Fig. 6 steady spin, above ω₀
    scale = math.sqrt(tube.bending_stiffness / (tube.mass_per_length * LENGTH**4))
    exact = rotating_beam_frequency(spin / scale) * scale
    fe = pb.small_vibration_frequencies(tube, spin)[0]
    assert fe == pytest.approx(exact, rel=1e-3)
    assert fe > 0.0546  # net stiffening above the non-rotating frequency


def test_time_integration_free_vibration_frequency(pb, tube):
    # A short, smooth spin pulse (ω̇ ∝ sin², length chosen so the second mode
    # is hardly excited) to a slow final rate; the tip then swings freely
    # (1 % of L: linear) at the linearized in-plane frequency.
    pulse = 4.0 * math.pi / 0.3422
    final_rate = 0.01 * 0.0546
    peak = 2.0 * final_rate / pulse

    def rate(t: float) -> tuple[float, float]:
        if t >= pulse:
            return final_rate, 0.0
        phase = 2.0 * math.pi * t / pulse
        return peak * (t / 2 - pulse / (4 * math.pi) * math.sin(phase)), peak * math.sin(
            0.5 * phase
        ) ** 2

    period = 2.0 * math.pi / 0.0546
    result = pb.simulate_spin(tube, rate, pulse + 10 * period, 1.0)
    after = result.t > pulse
    t, w = result.t[after], result.tip_transverse[after]
    i = np.flatnonzero(np.sign(w[1:]) != np.sign(w[:-1]))
    crossings = t[i] - w[i] * (t[i + 1] - t[i]) / (w[i + 1] - w[i])
    measured = math.pi / np.mean(np.diff(crossings))
    expected = pb.small_vibration_frequencies(tube, final_rate)[0]
    assert measured == pytest.approx(expected, rel=1e-3)
    amplitude = np.abs(w)
    assert amplitude[-100:].max() == pytest.approx(amplitude[:100].max(), rel=5e-3)  # no decay


def test_spin_up_law_starts_and_ends_smoothly(pb):
    assert pb.spin_up(0.0, 0.06, 1200.0) == (0.0, 0.0)
    assert pb.spin_up(600.0, 0.06, 1200.0) == pytest.approx((0.03, 1e-4))
    assert pb.spin_up(1500.0, 0.06, 1200.0) == (0.06, 0.0)
