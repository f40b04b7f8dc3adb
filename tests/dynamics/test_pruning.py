"""Load-set pruning: which A_k a motion excites, against the closed-form structure of D.

For ω = w(t) b3, α = ẇ b3, a0 = 0: D = [α×] + ωωᵀ − |ω|²U has D11 = D22 = −w²,
D21 = ẇ, D12 = −ẇ and all else zero, so exactly D_11, D_21, D_12, D_22 of the 12
force sets are active.  A pure translation along b1 excites only a0_1.
"""

from __future__ import annotations

import numpy as np
import pytest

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


def _sampled(motion, t_end):
    """The sampled verdict (the A_k on the samples), bypassing the spin-up shortcut."""
    from flexbody.dynamics.pruning import active_from_coefficients, load_coefficient_history

    return active_from_coefficients(load_coefficient_history(motion, t_end)[1])


_AXES = [
    [0, 0, 1],
    [1, 0, 0],
    [0, -1, 0],
    [1, 1, 0],
    [1, -1, 0],
    [1, 1, 1],
    [1, 2, 2],
    [0.6, 0.8, 0],
    [1, 1e-7, 0],
    [1, 1e-13, 0],
    [1e-7, 1e-7, 1],
    [1, 1 + 2e-16, 0],
    [3, 4, 12],
]


@pytest.mark.parametrize("axis", _AXES)
def test_spin_up_sets_from_the_rate_equal_the_sampled_sets(axis):
    """The spin-up shortcut (A_k = ρ̇ s_k + ρ² p_k from the axis) decides the same sets as
    the sampled A_k (the reference: load_coefficients on every sample), exactly, for axes
    with zero, equal, nearly equal and tiny components, and rates 0, small, large and
    negative, rise times shorter and longer than the scene."""
    from flexbody.dynamics.pruning import _spin_up_active

    decided = 0
    for rate in (0.0, 1e-9, 2.0, -3.5, 1e6):
        for rise, t_end in ((10.0, 20.0), (30.0, 20.0), (0.5, 7.0)):
            motion = SpinUp(axis, rate, rise)
            fast = _spin_up_active(motion, t_end, 1e-12, 4001)
            want = _sampled(motion, t_end)
            if fast is not None:
                decided += 1
                np.testing.assert_array_equal(fast, want)
            np.testing.assert_array_equal(active_load_sets(motion, t_end), want)
    assert decided >= 12  # the shortcut decides most cases (else it would be untested)


def test_spin_up_sets_from_the_rate_on_random_axes():
    """As above on 300 random axes (some components zeroed, some set equal), rates and
    rise times: every decided verdict equals the sampled one."""
    from flexbody.dynamics.pruning import _spin_up_active

    rng = np.random.default_rng(2026)
    decided = 0
    for _ in range(300):
        axis = rng.normal(size=3)
        axis[rng.random(3) < 0.3] = 0.0
        if rng.random() < 0.2:
            axis[1] = -axis[0]
        if not np.any(axis):
            axis[2] = 1.0
        motion = SpinUp(axis, float(rng.uniform(-10, 10)), float(rng.uniform(0.1, 30)))
        t_end = float(rng.uniform(0.1, 40))
        fast = _spin_up_active(motion, t_end, 1e-12, 4001)
        if fast is not None:
            decided += 1
            np.testing.assert_array_equal(fast, _sampled(motion, t_end))
    assert decided >= 250
