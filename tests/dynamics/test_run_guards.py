"""Run guards: table interpolants that leave their range, free bodies without inertia,
runs too large for memory, a reference step that does not resolve the scene, ζ ≥ 1.

Independent answers: scipy's CubicSpline and PchipInterpolator evaluated directly (and
the parabola through three rows in closed form), the inertia of a line mass about its
own axis (0), steps = duration/dt by hand, the resolution limit 2π/(10 ω) of the
synthetic model's known ω.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PchipInterpolator

from flexbody.core.errors import SceneError
from flexbody.core.model import write_model
from flexbody.dynamics.motion import (
    OVERSHOOT_SHARE,
    SpinUp,
    TabulatedMotion,
    interpolant_extremes,
)
from flexbody.dynamics.scene import bind_scene, check_run_size, load_scene
from flexbody.dynamics.scene_file import load_scene_file
from flexbody.dynamics.simulate import simulate_free, simulate_prescribed
from flexbody.dynamics.step_limit import peak_spin_rate
from tests import helpers

CORNER_TIMES = [0.0, 1.0, 2.0, 3.0, 20.0]
CORNER_W3 = [0.0, 0.0, 3.0, 3.0, 3.0]


def _table_csv(folder: Path, name: str, times, w3) -> Path:
    lines = ["t,v1,v2,v3,w1,w2,w3"] + [
        f"{t!r},0,0,0,0,0,{w!r}" for t, w in zip(times, w3, strict=True)
    ]
    path = folder / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _table_scene(folder: Path, table: str, extra: str = "", duration: float = 20.0) -> Path:
    write_model(folder / "model.h5", helpers.one_mode_model())
    return helpers.write_scene(
        folder,
        f"""
        [scene]
        name = "tab"
        model = "model.h5"
        duration = {duration}
        [motion]
        type = "table"
        file = "{table}"
        {extra}
        [[output.points]]
        name = "tip"
        position = [1.0, 0.0, 0.0]
        """,
    )


def _overshoots(record) -> list[str]:
    return [str(w.message) for w in record if "outside the tabulated range" in str(w.message)]


# ------------------------------------------------------------------ finding 1
def test_extremes_are_scipys_cubic_spline_extremes() -> None:
    """Exact extremes of the piecewise cubic = scipy's CubicSpline at the roots of its
    own derivative (and a 2e5-point grid within its spacing): -87.45 for the corner table,
    to 1e-9 relative."""
    t = np.array(CORNER_TIMES)
    y = np.array(CORNER_W3)
    spline = CubicSpline(t, y)
    roots = spline.derivative().roots(extrapolate=False)
    candidates = np.concatenate([t, roots])
    low, t_low, high, t_high = interpolant_extremes(t, spline.c[:, :, None])
    assert low[0] == pytest.approx(spline(candidates).min(), rel=1e-9)
    assert high[0] == pytest.approx(spline(candidates).max(), rel=1e-9)
    assert t_low[0] == pytest.approx(candidates[np.argmin(spline(candidates))], rel=1e-9)
    grid = spline(np.linspace(0.0, 20.0, 200_001))
    assert low[0] == pytest.approx(-87.45, abs=0.01)
    assert low[0] <= grid.min() + 1e-12 and grid.min() - low[0] < 1e-4


def test_corner_table_warns_once_naming_column_time_value_and_fix(tmp_path: Path) -> None:
    _table_csv(tmp_path, "m.csv", CORNER_TIMES, CORNER_W3)
    scene = _table_scene(tmp_path, "m.csv")
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        load_scene_file(scene)
        load_scene_file(scene)  # read twice, as a run does: said once
    said = _overshoots(record)
    assert len(said) == 1, said
    message = said[0]
    assert f"motion table {tmp_path / 'm.csv'}" in message
    assert "column w3 reaches -87.4511 at t = 14.1738" in message
    assert "[0, 3]" in message and 'interpolation = "pchip"' in message


def test_ramp_then_hold_overshoots_to_the_parabolas_peak(tmp_path: Path) -> None:
    """Three rows 0, 4, 4 at t = 0, 15, 20: the not-a-knot spline is the parabola through
    them, peak 49/12 = 4.0833 at t = 17.5 (by hand), 2.1 % of the range: warned (> 1 %)."""
    _table_csv(tmp_path, "ramp.csv", [0.0, 15.0, 20.0], [0.0, 4.0, 4.0])
    scene = _table_scene(tmp_path, "ramp.csv")
    with pytest.warns(UserWarning, match=r"reaches 4\.08333 at t = 17\.5,") as record:
        load_scene_file(scene)
    assert len(_overshoots(record)) == 1
    assert (49 / 12 - 4) / 4 > OVERSHOOT_SHARE


def test_smooth_table_is_not_warned(tmp_path: Path) -> None:
    """Dense samples of a smooth spin-up: the spline stays within 1 % of their range."""
    times = np.linspace(0.0, 20.0, 81)
    rate = np.array([SpinUp([0, 0, 1], 2.0, 15.0).state(t).angular_velocity[2] for t in times])
    _table_csv(tmp_path, "smooth.csv", times, rate)
    scene = _table_scene(tmp_path, "smooth.csv")
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        load_scene_file(scene)
    assert _overshoots(record) == []


def test_pchip_is_scipys_pchip_and_not_warned(tmp_path: Path) -> None:
    _table_csv(tmp_path, "m.csv", CORNER_TIMES, CORNER_W3)
    scene = _table_scene(tmp_path, "m.csv", 'interpolation = "pchip"')
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        motion = load_scene_file(scene).motion
    assert _overshoots(record) == []
    reference = PchipInterpolator(CORNER_TIMES, CORNER_W3)
    times = np.random.default_rng(3).uniform(0.01, 19.99, 50)
    hist = motion.states(times)
    np.testing.assert_allclose(hist.angular_velocity[:, 2], reference(times), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        hist.angular_acceleration[:, 2], reference(times, 1), rtol=0, atol=1e-12
    )
    assert peak_spin_rate(motion, 20.0) == pytest.approx(3.0, rel=1e-12)  # the table's own
    default = TabulatedMotion(np.array(CORNER_TIMES), np.zeros((5, 3)), motion.angular_velocity)
    spline = CubicSpline(CORNER_TIMES, CORNER_W3)  # the default is unchanged: scipy's spline
    np.testing.assert_allclose(default.states(times).angular_velocity[:, 2], spline(times))


def test_unknown_interpolation_is_refused(tmp_path: Path) -> None:
    _table_csv(tmp_path, "m.csv", CORNER_TIMES, CORNER_W3)
    scene = _table_scene(tmp_path, "m.csv", 'interpolation = "linear"')
    with pytest.raises(SceneError, match=r"\[motion\] interpolation: 'linear' is not an"):
        load_scene_file(scene)


def test_load_table_overshoot_is_warned(tmp_path: Path) -> None:
    """A torque table 0, 1, 1 at t = −1, 1, 2.5 (a parabola, peak 1.0208 by scipy)."""
    (tmp_path / "push.csv").write_text("t,x,y,z\n-1,0,0,0\n1,0,0,1\n2.5,0,0,1\n")
    peak = CubicSpline([-1.0, 1.0, 2.5], [0.0, 1.0, 1.0])(np.linspace(-1, 2.5, 100_001)).max()
    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    scene = helpers.write_scene(
        tmp_path,
        """
        [scene]
        name = "free"
        model = "model.h5"
        duration = 2.0
        [motion]
        type = "free"
        fixed = ["x", "y", "z", "rx", "ry"]
        [hub]
        mass = 1.0
        inertia = [1.0, 1.0, 1.0]
        [[loads]]
        kind = "torque"
        table = "push.csv"
        """,
    )
    with pytest.warns(UserWarning, match=r"\[\[loads\]\] #1 table: load table .*column z") as rec:
        load_scene_file(scene)
    (message,) = _overshoots(rec)
    assert f"reaches {peak:.6g}" in message


# ------------------------------------------------------------------ finding 2a
FREE_SCENE = """
[scene]
name = "free"
model = "model.h5"
duration = 1.0
[motion]
type = "free"
{fixed}
{hub}
[[loads]]
kind = "torque"
pulse = {{ amplitude = 1.0, rise_time = 0.5, axis = [0.0, 0.0, 1.0] }}
[integrator]
dt = 0.01
[[output.points]]
name = "tip"
position = [1.0, 0.0, 0.0]
"""


def _line_mass_model():
    """The one-mode body with all its mass on b1 (nodes on b1): inertia about b1 is 0."""
    return dataclasses.replace(helpers.one_mode_model(), inertia=np.diag([0.0, 1.5, 1.5]))


def test_free_body_without_inertia_about_its_axis_is_refused(tmp_path: Path) -> None:
    path = helpers.write_scene(tmp_path, FREE_SCENE.format(fixed="", hub=""))
    with pytest.raises(SceneError) as info:
        bind_scene(load_scene_file(path), _line_mass_model())
    message = str(info.value)
    assert "the rotation about b1 is free but the rigid inertia" in message
    assert "is 0 kg·m²" in message and "no [hub]" in message
    assert 'fixed = [..., "rx"]' in message and "rotary_inertia = true" in message


@pytest.mark.parametrize(
    ("fixed", "hub"),
    [('fixed = ["rx"]', ""), ("", "[hub]\nmass = 1.0\ninertia = [0.2, 0.1, 0.1]")],
)
def test_held_rotation_or_hub_inertia_binds(tmp_path: Path, fixed: str, hub: str) -> None:
    path = helpers.write_scene(tmp_path, FREE_SCENE.format(fixed=fixed, hub=hub))
    bound = bind_scene(load_scene_file(path), _line_mass_model())
    assert bound.free.model.inertia[0, 0] == pytest.approx(0.2 if hub else 0.0)


def test_singular_combination_of_rotations_is_refused(tmp_path: Path) -> None:
    """J = [[1, 1, 0], [1, 1, 0], [0, 0, 2]] with c = 0: J (1, −1, 0) = 0 by hand."""
    model = dataclasses.replace(
        helpers.one_mode_model(),
        inertia=np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 2.0]]),
        first_moment=np.zeros(3),
    )
    path = helpers.write_scene(tmp_path, FREE_SCENE.format(fixed="", hub=""))
    with pytest.raises(
        SceneError, match=r"combination 1 × rotation about b1 \+ -1 × rotation about b2 has no"
    ):
        bind_scene(load_scene_file(path), model)


# ------------------------------------------------------------------ finding 2b, 2c
def test_narrow_table_step_is_refused_before_integrating(tmp_path: Path) -> None:
    """Rows at t = 1 and 1.000001 (a jump over 1 µs): the step rule follows the
    spline's swing to a step that needs ~1e10 steps; refused, naming those rows."""
    _table_csv(tmp_path, "jump.csv", [0.0, 1.0, 1.000001, 20.0], [0.0, 0.0, 4.0, 4.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = load_scene(_table_scene(tmp_path, "jump.csv"))
    steps = math.ceil(20.0 / scene.time_step.dt - 1e-9)
    assert steps > 1e9
    with pytest.raises(SceneError) as info:
        check_run_size(scene)
    message = str(info.value)
    assert f"{steps:,} steps" in message and "GB available" in message
    assert "rows only 1e-06 s apart (t = 1 and 1.000001)" in message
    assert "output_interval" in message and "duration" in message


def test_given_dt_too_small_is_refused_with_the_step_count(tmp_path: Path) -> None:
    path = helpers.write_scene(
        tmp_path, helpers.SPIN_SCENE.replace("duration = 1.0", "duration = 20.0")
    )
    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    scene = load_scene(path, dt=1e-8)
    with pytest.raises(SceneError, match=r"--dt: the run is 2,000,000,000 steps of dt = 1e-08"):
        check_run_size(scene)


def test_limit_is_half_the_available_memory(tmp_path: Path, monkeypatch) -> None:
    """With 1 GB available: 0.5 GB allowed; 1e6 stored steps of the one-mode run
    (about 1.5 kB each) are refused, 1e4 are not."""
    from flexbody.dynamics import step_limit, sweep

    assert step_limit.MEMORY_FRACTION == sweep.MEMORY_FRACTION == 0.5  # one rule for both
    monkeypatch.setattr(step_limit, "available_memory", lambda: 2**30)
    path = helpers.write_scene(tmp_path, helpers.SPIN_SCENE)
    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    check_run_size(load_scene(path, dt=1e-4))  # 1e4 steps
    with pytest.raises(SceneError, match=r"more than 50% of the 1 GB available"):
        check_run_size(load_scene(path, dt=1e-6))


def test_simulate_functions_refuse_before_allocating() -> None:
    model = helpers.one_mode_model()
    with pytest.raises(SceneError, match=r"t_end = 20 with dt = 1e-08 is 2e\+09 steps"):
        simulate_prescribed(model, SpinUp([0, 0, 1], 1.0, 0.5), 20.0, dt=1e-8)
    with pytest.raises(SceneError, match=r"simulate_free: t_end = 20 with dt = 1e-08"):
        simulate_free(model, 20.0, initial_speeds=np.zeros(6), dt=1e-8, prescribed_axes=(3,))


def test_cli_refuses_in_one_line(tmp_path: Path) -> None:
    path = helpers.write_scene(
        tmp_path, helpers.SPIN_SCENE.replace("duration = 1.0", "duration = 20.0")
    )
    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    done = subprocess.run(
        [sys.executable, "-m", "flexbody", "run", str(path), "--dt", "1e-8", "--no-rebuild"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines[-1].startswith("flexbody: error: scene file") and "Traceback" not in done.stderr
    assert "2,000,000,000 steps" in lines[-1]


# ------------------------------------------------------------------ finding 4
def _reference_scene(folder: Path, extra: str = "") -> Path:
    write_model(folder / "model.h5", helpers.one_mode_model())
    return helpers.write_scene(
        folder,
        helpers.SPIN_SCENE.replace("dt = 0.01", extra or "dt = 0.01").replace(
            'model = "model.h5"', 'model = "model.h5"\nspec = "spec.toml"'
        ),
    )


def test_reference_dt_is_checked_against_the_runs_limit(tmp_path: Path) -> None:
    """Limit 2π/(10 max(ω, |ω_B|, 2π/T)): ω = 2 rad/s, peak spin 1, T = 0.5 s → the
    rise, 2π/(10 · 4π) = 0.05 s (by hand)."""
    from flexbody.cli.reference import check_reference_dt

    path = _reference_scene(tmp_path)
    limit = 2 * math.pi / (10 * max(helpers.OMEGA, 1.0, 2 * math.pi / 0.5))
    assert check_reference_dt(path, limit * 0.99) == ""
    assert check_reference_dt(path, None) == ""  # the scene's dt = 0.01
    with pytest.raises(SceneError, match=rf"--dt = 0.2 is above the resolution limit {limit:.4g}"):
        check_reference_dt(path, 0.2)
    note = check_reference_dt(path, 0.2, force=True)
    assert note.startswith("warning: time step forced: --dt = 0.2") and "2.5 steps" in note


def test_reference_without_model_checks_the_motion_and_says_so(tmp_path: Path) -> None:
    from flexbody.cli.reference import check_reference_dt

    path = _reference_scene(tmp_path)
    (tmp_path / "model.h5").unlink()
    assert "checked against the motion only" in check_reference_dt(path, 0.04)
    with pytest.raises(SceneError, match=r"rise time T = 0.5"):
        check_reference_dt(path, 0.2)


def test_reference_cli_refuses_before_meshing(tmp_path: Path) -> None:
    path = _reference_scene(tmp_path)
    done = subprocess.run(
        [sys.executable, "-m", "flexbody", "reference", str(path), "--dt", "0.2", "-o", "r"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "resolution limit 0.05" in done.stderr and not (tmp_path / "r").exists()


# ------------------------------------------------------------------ finding 5
@pytest.mark.parametrize("zeta", [1.0, 1.5, 100.0])
def test_overdamped_ratio_is_warned(tmp_path: Path, zeta: float) -> None:
    path = helpers.write_scene(
        tmp_path,
        helpers.SPIN_SCENE.replace("duration = 1.0", f"duration = 1.0\ndamping_ratio = {zeta}"),
    )
    with pytest.warns(UserWarning, match=rf"damping_ratio = {zeta:g} is ≥ 1: every mode is"):
        load_scene_file(path)


def test_underdamped_ratio_is_quiet_and_negative_refused(tmp_path: Path) -> None:
    quiet = helpers.write_scene(
        tmp_path,
        helpers.SPIN_SCENE.replace("duration = 1.0", "duration = 1.0\ndamping_ratio = 0.5"),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_scene_file(quiet).damping_ratio == 0.5
    bad = helpers.write_scene(
        tmp_path,
        helpers.SPIN_SCENE.replace("duration = 1.0", "duration = 1.0\ndamping_ratio = -0.1"),
        name="bad.toml",
    )
    with pytest.raises(SceneError, match="damping_ratio"):
        load_scene_file(bad)
