"""``flexbody sweep`` refuses grids that would run one point twice (docs/sweep.md).

Two kinds of refusal, each one :class:`SceneError` line naming the key, the values and
the fix:

- a value given twice, as the scene reads it: numbers by their value (``4`` and
  ``4.0``, ``1e0`` and ``1``), the method's name case-insensitively (the scene file
  matches it so), a spin-up's axis by its direction (``SpinUp`` normalizes it:
  ``[0,0,1]`` and ``[0,0,2]``, ``[1,2,3]`` and ``[3,6,9]``);
- a varied key that changes nothing at a grid point, from the scene code:
  ``rtol``/``atol`` under the fixed-step generalized-α method, ``rho_inf`` under an
  adaptive method, ``dt`` under an adaptive method with ``output_interval`` given,
  ``scene.tolerance`` (manual fidelity: only verdict thresholds; auto: another model),
  ``scene.motion_stiffness`` with ``compare = true`` (both theories run anyway).

The answers are the rules stated above (which pairs are one value, which keys a method
reads), not the code under test; the counterparts that do change the run — opposite
axes, a different number, ``rtol`` under RK45, ``rho_inf`` and ``dt`` under
generalized-α, ``motion_stiffness`` without ``compare`` — are accepted.  Exact string
checks (no numerical tolerance).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from flexbody.cli import main
from flexbody.core.errors import SceneError
from flexbody.core.model import write_model
from flexbody.dynamics.sweep import plan_sweep
from flexbody.dynamics.sweep_grid import parse_vary

from ..helpers import one_mode_model

SCENE = """\
[scene]
name = "grid"
model = "one.h5"
duration = 2.0
{scene}

[motion]
type = "spin-up"
axis = [0.0, 0.0, 1.0]
final_rate = 0.5
rise_time = 1.0

[integrator]
{integrator}

[output]
second_order = false

[[output.points]]
name = "tip"
position = [1.0, 0.0, 0.0]
"""


def _scene(folder: Path, scene: str = "", integrator: str = "dt = 0.01") -> Path:
    if not (folder / "one.h5").exists():
        write_model(folder / "one.h5", one_mode_model())
    path = folder / "scene.toml"
    path.write_text(SCENE.format(scene=scene, integrator=integrator), encoding="utf-8")
    return path


def _refused(vary: list[str], **scene) -> str:
    """The one-line refusal of planning ``vary`` on the scene."""
    folder = scene.pop("folder")
    with pytest.raises(SceneError) as info:
        plan_sweep(_scene(folder, **scene), vary, model=one_mode_model())
    message = str(info.value)
    assert "\n" not in message and "; fix: " in message
    return message


# ------------------------------------------------------------ a value given twice
@pytest.mark.parametrize(
    ("spec", "first", "second", "why"),
    [
        ("motion.final_rate=4,4.0", "4", "4.0", "the scene reads both as 4"),
        ("motion.final_rate=1e0,2,1", "1e0", "1", "the scene reads both as 1"),
        ("motion.final_rate=2,2", "2", "2", "the same value given twice"),
        ("scene.n_modes=2,2.0", "2", "2.0", "the scene reads both as 2"),
        ("integrator.method=RK45,rk45", "RK45", "rk45", "the scene reads both as RK45"),
        ("motion.axis=[0,0,1];[0,0,2]", "[0,0,1]", "[0,0,2]", "both are (0, 0, 1)"),
        (
            "motion.axis=[1,2,3];[0,1,0];[3,6,9]",
            "[1,2,3]",
            "[3,6,9]",
            "both are (0.267261, 0.534522, 0.801784)",  # (1, 2, 3)/√14
        ),
    ],
)
def test_a_value_given_twice_is_refused(spec, first, second, why) -> None:
    key = spec.split("=", 1)[0]
    with pytest.raises(SceneError) as info:
        parse_vary(spec, "spin-up")
    message = str(info.value)
    assert message.startswith(f"--vary {spec}: {key} values {first} and {second} are ")
    assert why in message
    assert message.endswith("the grid would run the same point twice; fix: give each value once")


@pytest.mark.parametrize(
    ("spec", "values"),
    [
        ("motion.axis=[0,0,1];[0,0,-1]", ([0.0, 0.0, 1.0], [0.0, 0.0, -1.0])),  # spin reversed
        ("motion.final_rate=4,4.5", (4, 4.5)),
        ("scene.compare=true,false", (True, False)),
        ("integrator.method=RK45,DOP853", ("RK45", "DOP853")),
    ],
)
def test_values_that_differ_are_kept(spec, values) -> None:
    assert parse_vary(spec, "spin-up").values == values


def test_constant_rates_are_not_normalized() -> None:
    """``ConstantRates`` keeps ω as given: ω = (0, 0, 1) and (0, 0, 2) are two motions."""
    vary = parse_vary("motion.angular_velocity=[0,0,1];[0,0,2]", "constant")
    assert vary.values == ([0.0, 0.0, 1.0], [0.0, 0.0, 2.0])


# ---------------------------------------------------- a key that changes nothing
def test_rtol_and_atol_under_generalized_alpha_are_refused(tmp_path) -> None:
    for key, spec in (("integrator.rtol", "1e-6,1e-8"), ("integrator.atol", "1e-9,1e-12")):
        message = _refused([f"{key}={spec}"], folder=tmp_path)
        value = f"{float(spec.split(',')[0]):g}"  # the first grid point's, as printed
        assert f"--vary grid point {key}={value}: {key} = {value} changes nothing" in message
        assert (
            "the generalized-alpha method takes a fixed step and ignores rtol and atol" in message
        )
        assert f"every value of {key} gives the same run here" in message
        assert f"fix: drop --vary {key}" in message and "adaptive [integrator] method" in message


def test_rtol_under_an_adaptive_method_is_a_parameter(tmp_path) -> None:
    plan = plan_sweep(
        _scene(tmp_path, integrator='method = "RK45"\ndt = 0.01'),
        ["integrator.rtol=1e-6,1e-8"],
        model=one_mode_model(),
    )
    assert [s.integrator.rtol for s in plan.scenes] == [1e-6, 1e-8]


def test_rho_inf_under_an_adaptive_method_is_refused(tmp_path) -> None:
    message = _refused(
        ["integrator.rho_inf=0.5,0.9"], folder=tmp_path, integrator='method = "RK45"'
    )
    assert "integrator.rho_inf = 0.5 changes nothing" in message
    assert "the RK45 method ignores it" in message
    fix = 'fix: drop --vary integrator.rho_inf, or give the scene [integrator] method = "'
    assert fix + 'generalized-alpha"' in message
    plan = plan_sweep(_scene(tmp_path), ["integrator.rho_inf=0.5,0.9"], model=one_mode_model())
    assert [s.integrator.rho_inf for s in plan.scenes] == [0.5, 0.9]


def test_dt_of_an_adaptive_method_with_an_output_interval_is_refused(tmp_path) -> None:
    adaptive = 'method = "RK45"\noutput_interval = 0.05'
    message = _refused(["integrator.dt=0.01,0.02"], folder=tmp_path, integrator=adaptive)
    assert "integrator.dt = 0.01 changes nothing" in message
    assert "the RK45 method chooses its own steps and output_interval sets the output" in message
    assert "fix: drop --vary integrator.dt" in message
    assert "remove [integrator] output_interval" in message
    for integrator in ('method = "RK45"', "output_interval = 0.05"):  # dt then matters
        plan = plan_sweep(
            _scene(tmp_path, integrator=integrator),
            ["integrator.dt=0.01,0.02"],
            model=one_mode_model(),
        )
        assert [s.integrator.dt for s in plan.scenes] == [0.01, 0.02]


def test_tolerance_is_refused_with_why(tmp_path) -> None:
    message = _refused(["scene.tolerance=0.01,0.02"], folder=tmp_path)
    assert "scene.tolerance = 0.01 changes no run" in message
    assert 'fidelity = "manual"' in message
    assert "truncation, stiffening_limit and stress_quasi_static verdicts" in message
    assert "fix: drop --vary scene.tolerance" in message
    message = _refused(["scene.tolerance=0.01,0.02"], folder=tmp_path, scene='fidelity = "manual"')
    assert "scene.tolerance = 0.01 changes no run" in message
    message = _refused(["scene.tolerance=0.01,0.02"], folder=tmp_path, scene='fidelity = "auto"')
    assert "scene.tolerance = 0.01 would need another model" in message
    assert "a sweep never rebuilds it; fix: build a model per tolerance" in message


def test_motion_stiffness_under_compare_is_refused(tmp_path) -> None:
    message = _refused(
        ["scene.motion_stiffness=true,false"], folder=tmp_path, scene="compare = true"
    )
    assert "scene.motion_stiffness = true changes nothing" in message
    assert "with compare = true both theories run at every point" in message
    assert "fix: drop --vary scene.motion_stiffness (or set [scene] compare = false)" in message
    plan = plan_sweep(
        _scene(tmp_path), ["scene.motion_stiffness=true,false"], model=one_mode_model()
    )
    assert [s.theories for s in plan.scenes] == [("present",), ("conventional",)]


def test_the_command_refuses_in_one_line(tmp_path, capsys) -> None:
    scene = _scene(tmp_path)
    argv = ["sweep", str(scene), "--vary", "integrator.rtol=1e-6,1e-8", "-o", str(tmp_path / "o")]
    assert main(argv) == 2
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert out.out == "" and len(lines) == 1
    assert lines[0].startswith("flexbody: error: --vary grid point integrator.rtol=1e-06: ")
    assert not (tmp_path / "o" / "sweep.csv").exists()
    argv[3] = "motion.final_rate=4,4.0"
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "flexbody: error: --vary motion.final_rate=4,4.0: motion.final_rate values 4 and 4.0 "
        "are one value written twice (the scene reads both as 4): the grid would run the same "
        "point twice; fix: give each value once"
    )
