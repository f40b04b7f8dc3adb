"""Load-set pruning: which A_k a motion excites, against the closed-form structure of D.

For ω = w(t) b3, α = ẇ b3, a0 = 0: D = [α×] + ωωᵀ − |ω|²U has D11 = D22 = −w²,
D21 = ẇ, D12 = −ẇ and all else zero, so exactly D_11, D_21, D_12, D_22 of the 12
force sets are active.  A pure translation along b1 excites only a0_1.
"""

from __future__ import annotations

import numpy as np

from flexbody.core.model import LOAD_SET_NAMES, FlexibleBodyModel
from flexbody.dynamics.motion import SpinUp, TabulatedMotion
from flexbody.dynamics.pruning import active_load_sets, missing_load_sets


def _names(mask):
    return [LOAD_SET_NAMES[k] for k in range(12) if mask[k]]


def test_planar_spin_excites_four_force_sets():
    mask = active_load_sets(SpinUp([0, 0, 1], 2.0, 10.0), 20.0)
    assert _names(mask) == ["D_11", "D_21", "D_12", "D_22"]


def test_spin_about_b1_excites_its_own_four():
    mask = active_load_sets(SpinUp([1, 0, 0], 2.0, 10.0), 20.0)
    assert _names(mask) == ["D_22", "D_32", "D_23", "D_33"]


def test_translation_along_b1_excites_a0_1_only():
    t = np.linspace(0, 10, 41)
    v = np.zeros((41, 3))
    v[:, 0] = np.sin(t)
    mask = active_load_sets(TabulatedMotion(t, v, np.zeros((41, 3))), 10.0)
    assert _names(mask) == ["a0_1"]


def test_general_motion_excites_all_force_sets():
    t = np.linspace(0, 5, 51)
    rng = np.random.default_rng(1)
    mask = active_load_sets(
        TabulatedMotion(t, rng.normal(size=(51, 3)), rng.normal(size=(51, 3))), 5.0
    )
    assert mask[:12].all()


def test_missing_sets_reported_but_not_rotary_zero_sets():
    nu = 1
    status = ["computed"] * 12 + ["not computed (no rotational inertia)"] * 9
    status[3] = "pruned (A_k = 0 throughout scene x)"
    model = FlexibleBodyModel.from_arrays(
        omega=[1.0],
        mass=1.0,
        first_moment=[1, 0, 0],
        inertia=np.eye(3),
        modal_momentum=np.zeros((nu, 3)),
        modal_first_moment=np.zeros((nu, 3, 3)),
        modal_second_moment=np.zeros((nu, nu, 3, 3)),
        motion_stiffness=np.zeros((21, nu, nu)),
        load_set_status=status,
    )
    mask = active_load_sets(SpinUp([0, 0, 1], 2.0, 10.0), 20.0)
    assert missing_load_sets(model, mask) == ["D_11 (pruned (A_k = 0 throughout scene x))"]
