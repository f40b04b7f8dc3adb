"""Motion stiffness of beam elements: Southwell coefficients, the 21 sets, Eq. 28/34 checks.

Southwell coefficients of a uniform cantilever spinning about an axis through
its root normal to the beam (ω² = ω₀² + K Ω², flapwise): K₁ = 1.1933,
K₂ = 6.4826 (Wright et al. 1982); −S⁽⁴⁾_ii (load −dm x1 b1) must equal K_i.
Tolerance 1 %: 40 Hermite elements with element-constant axial force converge
to < 0.05 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from dynamics.kinematics import load_coefficients
from preprocess.spec import Material

from ._beams import straight_beam

SOUTHWELL = (1.1933, 6.4826)


@pytest.fixture(scope="module")
def tube_model():
    model, _ = straight_beam(
        1.0,
        40,
        {
            "section": {"type": "tube", "outer_diameter": 0.02, "wall": 0.001},
            "rotary_inertia": False,
        },
        Material(7.0e10, 0.33, 2700.0),
        n_modes=4,
    )
    return model


def test_southwell_coefficients(tube_model):
    s4 = tube_model.motion_stiffness[3]
    # 4 modes = two pairs of repeated bending frequencies (kept whole)
    assert tube_model.omega[1] == pytest.approx(tube_model.omega[0], rel=1e-6)
    for j, expected in zip(range(4), (SOUTHWELL[0],) * 2 + (SOUTHWELL[1],) * 2, strict=True):
        assert -s4[j, j] == pytest.approx(expected, rel=0.01)


def test_spin_about_b3_stiffens(tube_model):
    s = tube_model.motion_stiffness
    a = load_coefficients([0, 0, 1.0], [0, 0, 0], [0, 0, 0])
    combined = np.einsum("k,kij->ij", a, s)
    assert np.linalg.eigvalsh(combined).min() > 0


def test_modal_forcing_equals_invariants(tube_model):
    """C_i·a0 + D:D_i = −Σ A_k (Φᵀ f⁽ᵏ⁾)_i for arbitrary motion (DESIGN.md §4)."""
    m = tube_model
    rng = np.random.default_rng(1)
    w, al, a0 = rng.standard_normal((3, 3))
    a = load_coefficients(w, al, a0)
    d_mat = (
        np.array([[0, -al[2], al[1]], [al[2], 0, -al[0]], [-al[1], al[0], 0]])
        + np.outer(w, w)
        - w @ w * np.eye(3)
    )
    lhs = m.modal_momentum @ a0 + np.einsum("ab,jab->j", d_mat, m.modal_first_moment)
    rhs = -m.modal_forcing[:, :12] @ a[:12]
    assert np.allclose(lhs, rhs, rtol=1e-10, atol=1e-12 * np.abs(lhs).max())


def test_twelve_sets_flag_the_couples():
    model, _ = straight_beam(
        1.0,
        10,
        {"section": {"type": "tube", "outer_diameter": 0.02, "wall": 0.001}},
        Material(7.0e10, 0.33, 2700.0),
        n_modes=2,
        load_set_count=12,
    )
    assert all(s == "computed" for s in model.load_set_status[:12])
    assert all("not computed" in s for s in model.load_set_status[12:])
    assert np.all(model.motion_stiffness[12:] == 0)
