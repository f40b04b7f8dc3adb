"""Second-order (foreshortening) displacement of a solid cantilever: closed form, 1 %.

Body: 1 m × 20 mm (b2) × 40 mm (b3) steel-like box (meshes/cantilever.py), P2
hexahedra 20 × 2 × 2, clamped at x1 = 0, 12 modes; output points at the tip
centre (L, 0, 0) — a node of the mesh — and at mid-span.  A static tip load P
along b2 or b3, represented by the model's own modal static response
``q = Φᵀ f / ω²``, deflects the tip by δ; Euler–Bernoulli gives the axial motion
of the tip ``−½ ∫₀ᴸ w′² dx = −0.6 δ²/L`` (w the cubic of a tip load).  The
solid's matrices come from the 3-D stress of a unit point load at the node
(reciprocity, docs/theory.md): away from the tip that stress is the uniform
axial stress 1/A (Saint-Venant), and what differs from the beam formula is of
order (h/L)² = 0.16 % (the bending-strain part of ε₂ and shear) and the local
field at the loaded node.  Measured at the tip: 0.20 % (b2) and 0.15 % (b3)
against −0.6 δ²/L with the model's δ, which is itself within 0.7 % of
P L³/(3EI) (mesh stiffness of a 20-cell P2 beam); 1 % is asserted for both, and
for mid-span against the same cubic with the model's δ.
"""

from __future__ import annotations

import numpy as np
import pytest

from dynamics.second_order import second_order_displacements

from .conftest import REPO

L, W, H = 1.0, 0.02, 0.04
E, RHO = 2.1e11, 7850.0
LOAD = 1000.0


@pytest.fixture(scope="module")
def solid_model():
    from preprocess.pipeline import build_model
    from preprocess.spec import spec_from_dict

    data = {
        "model": {"name": "second_order_box"},
        "geometry": {
            "source": str(REPO / "meshes" / "cantilever.py"),
            "parameters": {
                "length": L,
                "width": W,
                "height": H,
                "n_length": 20,
                "n_width": 2,
                "n_height": 2,
                "hex": True,
            },
        },
        "mesh": {"order": 2, "element": "hex"},
        "materials": {"body": {"E": E, "nu": 0.3, "rho": RHO}},
        "clamp": {"group": "clamp"},
        "modes": {"count": 12},
    }
    points = np.array([[L, 0.0, 0.0], [0.5 * L, 0.0, 0.0]])
    return build_model(spec_from_dict(data, REPO), quiet=True, output_points=points).model


@pytest.mark.parametrize(("direction", "second_moment"), [(1, H * W**3 / 12), (2, W * H**3 / 12)])
def test_static_tip_load_shortening_matches_closed_form(solid_model, direction, second_moment):
    model = solid_model
    tip, mid = model.second_order_nodes
    assert np.allclose(model.nodes[tip], [L, 0, 0]) and np.allclose(model.nodes[mid], [0.5, 0, 0])
    force = np.zeros(3)
    force[direction] = LOAD
    q = model.phi[tip].T @ force / model.omega**2
    deflection = model.phi[tip, direction] @ q
    assert deflection == pytest.approx(LOAD * L**3 / (3 * E * second_moment), rel=0.01)
    u2 = second_order_displacements(model.second_order_matrices, q[None])[0]
    assert u2[0, 0] == pytest.approx(-0.6 * deflection**2 / L, rel=0.01)
    # mid-span: −½∫₀^{L/2} w′² of the tip-load cubic with the model's amplitude δ:
    # (P/EI)² → (3δ/L³)², so −(9δ²/(8L⁶))(4L²a³/3 − L a⁴ + a⁵/5), a = L/2
    a = 0.5 * L
    expected_mid = -9 * deflection**2 / (8 * L**6) * (4 * L**2 * a**3 / 3 - L * a**4 + a**5 / 5)
    assert u2[1, 0] == pytest.approx(expected_mid, rel=0.01)
    # no second-order motion across the axis from a load in one bending plane (symmetry)
    assert np.abs(u2[0, 1:]).max() < 1e-6 * np.abs(u2[0, 0])
