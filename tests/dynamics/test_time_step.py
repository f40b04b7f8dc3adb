"""The one time-step rule (issue 23): the step a run takes without ``dt``, the step
``fidelity = "auto"`` takes for its tolerance, and the limit a given ``dt`` must meet.

The expected steps are written out from the rule's statement (periods 2π/ω divided
by the steps per period), not taken from the code; they are compared exactly (the
same two divisions) or, where a run grid is involved, to round-off.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from flexbody.core.model import N_LOAD_SETS, FlexibleBodyModel
from flexbody.dynamics.motion import ConstantRates, SpinUp, TabulatedMotion
from flexbody.dynamics.scene import load_scene
from flexbody.dynamics.simulate import simulate_free, simulate_prescribed
from flexbody.dynamics.step_limit import (
    choose_time_step,
    period_error,
    steps_per_period,
    time_step_limit,
)

from .. import helpers


def _two_mode_model(static_correction: bool) -> FlexibleBodyModel:
    """ω = 2 and 50 rad/s; the second optionally a static-correction vector."""
    nu = 2
    model = FlexibleBodyModel.from_arrays(
        omega=[2.0, 50.0],
        mass=1.0,
        first_moment=np.zeros(3),
        inertia=np.eye(3),
        modal_momentum=np.zeros((nu, 3)),
        modal_first_moment=np.zeros((nu, 3, 3)),
        modal_second_moment=np.zeros((nu, nu, 3, 3)),
        motion_stiffness=np.zeros((N_LOAD_SETS, nu, nu)),
    )
    if static_correction:
        model = dataclasses.replace(model, static_correction_modes=np.array([1]))
    return model


def test_steps_per_period_keeps_the_leading_period_error_within_the_tolerance():
    # N = max(20, ⌈2π/√(12 tol)⌉): (2π/N)²/12 ≤ tol, and the exact trapezoidal error
    # 2π/N / (2 arctan(π/N)) − 1 (ρ∞ = 1, also the implicit midpoint rule's) is below it
    assert steps_per_period(None) == 30
    assert steps_per_period(0.01) == 20  # 2π/√0.12 = 18.1: the floor
    assert steps_per_period(1e-3) == 58  # 2π/√0.012 = 57.4
    for tol in np.geomspace(1e-6, 0.3, 40):
        n = steps_per_period(float(tol))
        assert (2 * math.pi / n) ** 2 / 12 <= tol
        assert period_error(2 * math.pi / n, 1.0) <= tol
        assert n == 20 or (2 * math.pi / (n - 1)) ** 2 / 12 > tol  # the fewest that do
    with pytest.raises(ValueError, match="tolerance"):
        steps_per_period(0.0)


def test_default_is_thirty_steps_of_every_mode_and_the_spin_and_300_per_run():
    # the engine's default (no dt, no tolerance): 1/30 of the shortest period of the
    # modes (a static-correction vector too) and of the spin, at most duration/300
    model = _two_mode_model(static_correction=True)
    spin = ConstantRates(np.zeros(3), [0.0, 0.0, 80.0])
    slow = ConstantRates(np.zeros(3), [0.0, 0.0, 0.5])
    choice = choose_time_step(model, slow, 1000.0)
    assert choice.dt == 2.0 * math.pi / 50.0 / 30
    assert "1/30 of the period 0.1257 s of mode 2 (a static-correction vector" in choice.reason
    assert choose_time_step(model, spin, 1000.0).dt == 2.0 * math.pi / 80.0 / 30
    short = choose_time_step(model, slow, 0.3)
    assert short.dt == 0.3 / 300 and short.reason.startswith("duration/300 = 0.3/300 s (")
    # the former simulate.default_time_step, written out: the same numbers
    for motion, duration in ((slow, 1000.0), (spin, 1000.0), (slow, 0.3)):
        fastest = max(50.0, float(np.linalg.norm(motion.angular_velocity)))
        former = min(duration / 300, 2.0 * np.pi / fastest / 30)
        assert choose_time_step(model, motion, duration).dt == former


def test_tolerance_resolves_the_vibration_modes_and_keeps_the_motion_resolved():
    # fidelity = "auto": N(tol) steps per period of the fastest kept *vibration* mode
    # (the static-correction vector at 50 rad/s is not followed), the frame's spin and
    # spin-up at the resolution limit, 10 steps per period
    model = _two_mode_model(static_correction=True)
    slow = SpinUp([0, 0, 1], final_rate=1.0, rise_time=5.0)
    choice = choose_time_step(model, slow, 10.0, tolerance=1e-3)
    assert choice.dt == 2.0 * math.pi / 2.0 / 58  # the former fidelity formula
    assert "mode 1 (ω = 2 rad/s), the fastest kept vibration mode" in choice.reason
    assert "tolerance 0.001" in choice.reason
    # a spin faster than 20/10 · ω₁: the limit binds (the former rule's 2π/ω₁/20 would
    # have been refused as a --dt above the resolution limit)
    fast = ConstantRates(np.zeros(3), [0.0, 0.0, 8.0])
    choice = choose_time_step(model, fast, 10.0, tolerance=0.01)
    assert choice.dt == 2.0 * math.pi / 8.0 / 10
    assert "the peak spin rate |ω| = 8 rad/s (resolution limit)" in choice.reason
    limit, _ = time_step_limit(model, fast, 10.0)
    assert choice.dt <= limit
    # a spin-up rising faster than ω₁
    quick = SpinUp([0, 0, 1], final_rate=0.5, rise_time=0.5)
    assert choose_time_step(model, quick, 10.0, tolerance=0.01).dt == 0.5 / 10


@pytest.mark.parametrize("method", ["generalized-alpha", "implicit-midpoint"])
def test_every_chosen_step_is_within_the_resolution_limit(method):
    # across models, motions, durations and tolerances (default included)
    rng = np.random.default_rng(8)
    table = TabulatedMotion(
        time=[0.0, 0.7, 1.0, 3.0],
        velocity=np.zeros((4, 3)),
        angular_velocity=[[0, 0, 0], [0, 0, 9.0], [0, 3.0, 0], [0, 0, 0]],
    )
    for _ in range(30):
        model = _two_mode_model(static_correction=bool(rng.integers(2)))
        motion = [
            SpinUp([0, 0, 1], float(rng.uniform(0.1, 200)), float(rng.uniform(0.05, 5))),
            ConstantRates(np.zeros(3), rng.normal(size=3) * float(rng.uniform(0, 100))),
            table,
        ][int(rng.integers(3))]
        duration = float(rng.uniform(0.1, 20))
        limit, _ = time_step_limit(model, motion, duration, method)
        for tolerance in (None, 0.05, 1e-3):
            dt = choose_time_step(model, motion, duration, method=method, tolerance=tolerance).dt
            assert dt <= limit


def test_limit_message_and_adaptive_methods():
    model = _two_mode_model(static_correction=False)
    slow = ConstantRates(np.zeros(3), [0.0, 0.0, 0.5])
    limit, why = time_step_limit(model, slow, 10.0)
    assert limit == 2 * math.pi / 50.0 / 10
    assert why.startswith("generalized-α for mode 2 (ω = 50 rad/s): 10 steps per period 0.1257")
    assert "period error is 3.2% (ρ∞ = 0.9)" in why
    assert time_step_limit(model, slow, 10.0, "RK45")[0] is None
    spacing = choose_time_step(model, slow, 10.0, method="DOP853")
    assert spacing.dt == 2.0 * math.pi / 50.0 / 30
    assert spacing.reason.startswith("output spacing only (DOP853 chooses its own steps)")
    with pytest.raises(ValueError, match="unknown method"):
        choose_time_step(model, slow, 10.0, method="euler")


def test_runs_without_dt_take_the_chosen_step_and_say_why():
    model = _two_mode_model(static_correction=False)
    motion = SpinUp([0, 0, 1], final_rate=3.0, rise_time=2.0)
    run = simulate_prescribed(model, motion, 4.0)
    choice = choose_time_step(model, motion, 4.0)
    # the run's grid divides the duration: its step is the largest ≤ the chosen one
    n = math.ceil(4.0 / choice.dt - 1e-9)
    assert run.info["dt"] == pytest.approx(4.0 / n, rel=1e-14)
    assert run.info["dt_reason"] == choice.reason
    assert "dt_reason" not in simulate_prescribed(model, motion, 4.0, dt=0.01).info
    # free motion: the initial rates held
    free = simulate_free(model, 1.0, initial_speeds=[0, 0, 0, 0, 0, 80.0])
    assert free.info["dt"] == pytest.approx(1.0 / math.ceil(80.0 * 30 / (2 * math.pi)), rel=1e-14)
    assert "the peak spin rate |ω| = 80 rad/s" in free.info["dt_reason"]
    assert "the implicit midpoint rule's period error" in free.info["dt_reason"]


SCENE = """
[scene]
name = "steps"
model = "../models/one_mode.h5"
duration = 100.0
{fidelity}
[motion]
type = "constant"
angular_velocity = [0.0, 0.0, 0.5]
{integrator}
"""


def _scene(tmp_path: Path, *, fidelity="", integrator="", name="scene.toml") -> Path:
    helpers.write_models(tmp_path / "models")
    text = SCENE.format(fidelity=fidelity, integrator=integrator)
    return helpers.write_scene(tmp_path / "scenes", text, name=name)


def test_scene_time_step_is_given_or_chosen(tmp_path: Path):
    # the one-mode model: ω₁ = 2 rad/s, spin 0.5 rad/s, 100 s (duration/300 > 1/30 period)
    chosen = load_scene(_scene(tmp_path)).time_step
    assert chosen.dt == 2.0 * math.pi / 2.0 / 30  # default: 1/30 of the mode's period
    assert "mode 1 (ω = 2 rad/s)" in chosen.reason
    auto = load_scene(_scene(tmp_path, fidelity='fidelity = "auto"\ntolerance = 0.001')).time_step
    assert auto.dt == 2.0 * math.pi / 2.0 / 58 and "tolerance 0.001" in auto.reason
    given = _scene(tmp_path, integrator="[integrator]\ndt = 0.05", name="given.toml")
    assert load_scene(given).time_step.dt == 0.05
    assert load_scene(given).time_step.reason == "given ([integrator] dt = 0.05)"
    assert load_scene(given, dt=0.02).time_step.reason == "given (--dt = 0.02)"
    forced = load_scene(given, dt=0.5, force=True).time_step
    assert (
        forced.dt == 0.5 and "time step forced: dt = 0.5 is above the resolution" in forced.reason
    )


def test_an_output_interval_that_is_no_whole_number_of_steps_is_said(tmp_path):
    """output_interval 0.01 with steps of 0.0015 (0.01 / 0.0015 = 6.67): the samples lie
    7 steps = 0.0105 apart, by hand; the run says so, and stores them there."""
    import warnings

    from flexbody.dynamics.motion import SpinUp
    from flexbody.dynamics.simulate import simulate_prescribed

    from .. import helpers

    model = helpers.one_mode_model()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate_prescribed(
            model, SpinUp([0, 0, 1], 1.0, 1.0), 0.3, dt=0.0015, output_interval=0.01
        )
    said = [str(w.message) for w in caught if "output_interval" in str(w.message)]
    assert len(said) == 1 and "every 7 steps, 0.0105 apart" in said[0] and "fix: " in said[0]
    assert result.t[1] - result.t[0] == pytest.approx(0.0105, rel=1e-12)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate_prescribed(model, SpinUp([0, 0, 1], 1.0, 1.0), 0.3, dt=0.001, output_interval=0.01)
    assert not [w for w in caught if "output_interval" in str(w.message)]  # 10 steps: exact


def test_loose_adaptive_tolerances_are_said(tmp_path):
    """RK45 with atol 1e-4 on a spinning beam (8 modes; tests/reference_models): its modal
    coordinates are off the converged solution (DOP853 at rtol 1e-10, the reference) by
    more than 1 % of their peak (3.4 % measured), and the run says so, naming atol and the
    fix; with the default tolerances it is within 1e-4 and says nothing."""
    import warnings

    from flexbody.dynamics.motion import SpinUp
    from flexbody.dynamics.simulate import simulate_prescribed

    from ..reference_models import beam_reference

    model = beam_reference.cantilever(n_elements=10, n_modes_per_plane=2).model
    motion = SpinUp([0, 0, 1], 2.0, 10.0)
    converged = simulate_prescribed(
        model, motion, 5.0, method="DOP853", rtol=1e-10, atol=1e-12, dt=0.05
    )
    scale = float(np.abs(converged.q).max())
    for atol, loose in ((1e-4, True), (1e-10, False)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            run = simulate_prescribed(model, motion, 5.0, method="RK45", atol=atol, dt=0.05)
        error = float(np.abs(run.q - converged.q).max()) / scale
        said = [str(w.message) for w in caught if "exceed" in str(w.message)]
        if loose:
            assert error > 0.01
            assert len(said) == 1 and "atol 0.0001 = " in said[0]
            assert "of the largest modal coordinate" in said[0] and "fix: " in said[0]
        else:
            assert error < 1e-4 and not said


@pytest.mark.parametrize("duration, exact", [(0.31, True), (0.305, False)])
def test_the_engine_step_fits_the_output_interval(tmp_path, duration, exact):
    """No dt given, output_interval 0.01 over 0.31 s (31 intervals): the engine's step is
    lowered to 0.01 / ceil(0.01 / its step), so the samples lie 0.01 apart (by hand), and
    the time-step line says so; over 0.305 s (30.5 intervals: no uniform 0.01 grid ends
    at 0.305) the step is the engine's and the run says how far apart its samples lie."""
    import warnings

    from flexbody.core.model import write_model
    from flexbody.dynamics.results import run_scene
    from flexbody.dynamics.scene import load_scene

    from .. import helpers

    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    text = helpers.SPIN_SCENE.replace("dt = 0.01\n", "output_interval = 0.01\n")
    text = text.replace("duration = 1.0\n", f"duration = {duration}\n", 1)
    assert f"duration = {duration}" in text and "output_interval = 0.01" in text
    scene_path = tmp_path / "scene.toml"
    scene_path.write_text(text)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = load_scene(scene_path)
        run = run_scene(scene)
    said = [str(w.message) for w in caught if "not a whole number of time steps" in str(w.message)]
    t = next(iter(run.runs.values())).result.t
    if exact:
        assert "so that output_interval 0.01 is" in scene.time_step.reason
        np.testing.assert_allclose(np.diff(t), 0.01, rtol=1e-9)
        assert not said
    else:
        assert "so that output_interval" not in scene.time_step.reason
        assert len(said) == 1


def test_the_library_call_fits_its_step_to_the_output_interval_too():
    """simulate_prescribed without dt (the policy's step, 0.31 / 300 s here) and with
    output_interval 0.01 over 0.31 s: the samples lie 0.01 apart (by hand), as a scene's."""
    from flexbody.dynamics.motion import SpinUp
    from flexbody.dynamics.simulate import simulate_prescribed

    from .. import helpers

    result = simulate_prescribed(
        helpers.one_mode_model(), SpinUp([0, 0, 1], 1.0, 0.5), 0.31, output_interval=0.01
    )
    np.testing.assert_allclose(np.diff(result.t), 0.01, rtol=1e-9)
    assert "so that output_interval 0.01 is" in result.info["dt_reason"]
