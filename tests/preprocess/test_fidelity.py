"""fidelity = "auto": the excitation bandwidth, the choices, and accuracy at lower cost.

The accuracy reference here is a converged manual model of the same mesh (12 modes,
all 12 force sets, a step 4× finer): the automatic model (fewer modes + static
correction + pruned sets + its own step) must reproduce its tip history to the
stated tolerance.  (The comparison with the full-order nonlinear FE is the
accuracy-vs-speed benchmark's job.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dynamics.motion import SpinUp

REPO = Path(__file__).resolve().parents[2]


def test_excitation_bandwidth_of_eq1_spin_up():
    """Eq. 1's α(t) = (Ω/T)(1 − cos 2πt/T) is a raised-cosine pulse of length T: its
    energy lies within a few multiples of 2π/T (99.9 % below ≈ 3.3 · 2π/T)."""
    from preprocess.fidelity import excitation_bandwidth

    for rise in (2.0, 30.0):
        omega_exc, omega_max = excitation_bandwidth(SpinUp([0, 0, 1], 5.0, rise), 2 * rise)
        assert 1.0 < omega_exc * rise / (2 * np.pi) < 6.0
        assert omega_max == pytest.approx(5.0)


def _spec():
    from preprocess.spec import spec_from_dict

    return spec_from_dict(
        {
            "geometry": {
                "source": str(REPO / "meshes" / "cantilever.py"),
                "parameters": {"n_length": 24, "n_width": 2, "n_height": 4, "hex": True},
            },
            "mesh": {"order": 2, "element": "hex"},
            "materials": {"body": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
            "modes": {"count": 12},
        },
        REPO,
    )


def test_auto_fidelity_meets_tolerance_with_fewer_modes():
    import dataclasses

    from dynamics.simulate import simulate_prescribed
    from preprocess.fidelity import choose_fidelity
    from preprocess.pipeline import build_model

    spec = _spec()
    reference = build_model(spec, quiet=True).model
    omega1 = reference.omega[0]
    period = 2 * np.pi / omega1
    motion = SpinUp([0, 0, 1], 1.5 * omega1, 6 * period)
    duration = 9 * period
    tolerance = 0.01
    choice = choose_fidelity(spec, motion, duration, tolerance)
    auto = build_model(choice.spec, quiet=True, load_sets=choice.load_sets).model
    assert choice.spec.modes.count < 12
    assert int(np.sum(choice.load_sets[:12])) == 4  # planar spin: D_11, D_21, D_12, D_22

    tip = int(np.argmin(np.linalg.norm(reference.nodes - [1.0, 0, 0], axis=1)))
    ref = simulate_prescribed(reference, motion, duration, dt=choice.time_step / 4)
    got = simulate_prescribed(auto, motion, duration, dt=choice.time_step)
    u_ref = ref.q @ reference.phi[tip, 1]
    u_auto = np.interp(ref.t, got.t, got.q @ auto.phi[tip, 1])
    peak = np.abs(u_ref).max()
    assert np.abs(u_auto - u_ref).max() < tolerance * peak
    assert dataclasses.is_dataclass(choice.spec)
