"""The command line: handlers call the library; user errors exit 2 without a traceback."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flexbody.dynamics
from flexbody.cli import main
from flexbody.core.model import N_LOAD_SETS, write_model

from .. import helpers

REPO = Path(flexbody.dynamics.__file__).resolve().parents[2]


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# ------------------------------------------------------------------- inspect
def test_inspect_reports_model(tmp_path: Path, capsys) -> None:
    path = helpers.write_models(tmp_path)["three"]
    code, out, err = run_cli(capsys, "inspect", str(path))
    assert code == 0 and err == ""
    assert "units: SI (length m, mass kg, time s, force N)" in out
    assert "nodes: 3" in out and "modes: 3" in out
    assert "mass m = 4 kg" in out
    # frequency table: ω = 3 rad/s -> f = 3/(2π) = 0.477464829 Hz
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if "omega [rad/s]" in line)
    assert "f [Hz]" in lines[header]
    table = {}
    for line in lines[header + 1 : header + 4]:
        mode, w, f, *note = line.split(maxsplit=3)
        table[int(mode)] = (float(w), float(f), " ".join(note))
    # printed with 8 significant digits: rounding error ≤ 5e-8 relative
    assert table[1][:2] == pytest.approx((1.0, 1.0 / (2 * math.pi)), rel=1e-7)
    assert table[3][:2] == pytest.approx((3.0, 3.0 / (2 * math.pi)), rel=1e-7)
    assert "repeated-frequency cluster 1" in table[2][2] and "cluster" not in table[1][2]
    assert "n_modes values that keep clusters whole: 1, 3" in out
    assert "computed: 21 of 21 load sets" in out
    assert "S symmetry check passed" in out


def test_inspect_flags_asymmetric_motion_stiffness(tmp_path: Path, capsys) -> None:
    model = helpers.three_mode_model()
    s = np.zeros((N_LOAD_SETS, 3, 3))
    s[4, 0, 1] = 1.0  # S^(5) not symmetric: relative asymmetry 1
    s[4, 1, 0] = 0.0
    s[3] = np.eye(3)  # S^(4) symmetric
    path = write_model(
        tmp_path / "asym.h5",
        type(model).from_arrays(
            omega=model.omega,
            mass=model.mass,
            first_moment=model.first_moment,
            inertia=model.inertia,
            modal_momentum=model.modal_momentum,
            modal_first_moment=model.modal_first_moment,
            modal_second_moment=model.modal_second_moment,
            motion_stiffness=s,
            load_set_status=("computed",) * 12 + ("not computed (no rotational inertia)",) * 9,
        ),
    )
    # issue 19 item 6: the schema promises S⁽ᵏ⁾ symmetric, so a file that breaks the
    # promise is refused on read (it used to be described with a FAILED line)
    code, out, err = run_cli(capsys, "inspect", str(path))
    assert code == 2
    assert out == ""
    assert "dataset '/motion_stiffness/S' set 5 (D_21) is not symmetric" in err


# ------------------------------------------------------------------- errors
def test_inspect_missing_model_exits_2(tmp_path: Path, capsys) -> None:
    code, out, err = run_cli(capsys, "inspect", str(tmp_path / "none.h5"))
    assert code == 2 and out == ""
    assert "does not exist" in err and "flexbody build SPEC.toml -o" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_run_bad_scene_exits_2_with_message(tmp_path: Path, capsys) -> None:
    helpers.write_models(tmp_path)
    scene = helpers.write_scene(
        tmp_path,
        """
        [scene]
        name = "bad"
        model = "one_mode.h5"
        duration = 1.0
        n_modes = 2
        [motion]
        type = "constant"
        """,
    )
    code, out, err = run_cli(capsys, "run", str(scene), "-o", str(tmp_path / "out"))
    assert code == 2 and out == ""
    assert str(scene) in err and "[scene] n_modes" in err and "out of range" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing written


def test_campbell_rejects_zero_axis(tmp_path: Path, capsys) -> None:
    path = helpers.write_models(tmp_path)["one"]
    argv = ["campbell", str(path), "--spin-axis", "0", "0", "0", "--max-speed", "3"]
    code, _, err = run_cli(capsys, *argv, "-o", str(tmp_path / "c"))
    assert code == 2 and "--spin-axis must not be the zero vector" in err


def test_campbell_rejects_nan_speed(tmp_path: Path, capsys) -> None:
    argv = ["campbell", "m.h5", "--spin-axis", "0", "0", "1", "--max-speed", "nan", "-o", "c"]
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "not a finite number" in capsys.readouterr().err


def test_subprocess_bad_scene_no_traceback(tmp_path: Path) -> None:
    scene = helpers.write_scene(
        tmp_path,
        '[scene]\nname = "x"\nmodel = "absent.h5"\nduration = 1.0\n[motion]\ntype = "constant"\n',
    )
    proc = subprocess.run(
        [sys.executable, "-m", "flexbody", "run", str(scene), "-o", str(tmp_path / "o")],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "absent.h5 does not exist" in proc.stderr
    assert "flexbody build SPEC.toml -o" in proc.stderr


# ---------------------------------------------------------------------- run
def test_run_writes_files_and_summary(tmp_path: Path, capsys) -> None:
    helpers.write_models(tmp_path)
    # a0 = (0, a_y, 0) step from t = 0 on (ω = 0): q = −(C_y a_y/ω1²)(1 − cos ω1 t),
    # peak |u_tip| = 1.1 · 2 C_y a_y / ω1² (S⁽²⁾ = 0, so both theories agree).
    a_y = 0.4
    scene = helpers.write_scene(
        tmp_path,
        f"""
        [scene]
        name = "cli_step"
        model = "one_mode.h5"
        duration = 3.0
        compare = true
        [motion]
        type = "table"
        t = [-1.0, 0.0, 2.0, 4.0]
        velocity = [[0, {-a_y}, 0], [0, 0, 0], [0, {2 * a_y}, 0], [0, {4 * a_y}, 0]]
        angular_velocity = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]
        [integrator]
        method = "DOP853"
        rtol = 1e-11
        atol = 1e-13
        output_interval = 0.01
        [[output.points]]
        name = "tip"
        position = [1.05, 0.0, 0.0]
        """,
    )
    out_dir = tmp_path / "out"
    code, out, err = run_cli(capsys, "run", str(scene), "-o", str(out_dir))
    assert code == 0, err
    assert "modes used: 1 of 1" in out
    assert (
        "tip: requested (1.05, 0, 0) -> node 2 (FEM label 3 in an MBDyn export) at (1, 0, 0) m, "
        "distance 0.05 m"
    ) in out
    assert "method: DOP853" in out
    assert re.search(r"present: \d+ steps, wall time", out)
    peaks = [float(x) for x in re.findall(r"peak \|u\| at tip: ([\d.e+-]+) m", out)]
    expected = 1.1 * 2 * helpers.C_Y * a_y / helpers.OMEGA**2
    # sampling every 0.01 s: sampled peak within 1 − cos(ω1·0.005) = 5e-5 relative
    assert peaks == pytest.approx([expected, expected], rel=1e-4)
    for name in (
        "results.h5",
        "results.csv",
        "results_present.csv",
        "results_conventional.csv",
        "displacement_tip.png",
        "hub_torque.png",
    ):
        assert (out_dir / name).is_file()
        assert str(out_dir / name) in out


# The example and Campbell computations belong to the engine and are tested
# there (the simple example takes ~25 s); here only the handlers' wiring is
# checked: the library function receives the parsed arguments and its path is
# printed.
def test_example_simple_calls_library(tmp_path: Path, capsys, monkeypatch) -> None:
    from flexbody.dynamics import examples

    calls = []

    def fake(outdir):
        calls.append(Path(outdir))
        return Path(outdir) / "simple.csv"

    monkeypatch.setattr(examples, "write_simple_example", fake)
    code, out, err = run_cli(capsys, "example", "simple", "-o", str(tmp_path))
    assert code == 0, err
    assert calls == [tmp_path]
    assert str(tmp_path / "simple.csv") in out


def test_campbell_calls_library(tmp_path: Path, capsys, monkeypatch) -> None:
    from flexbody.dynamics import campbell

    path = helpers.write_models(tmp_path)["three"]
    calls = []

    def fake(model, spin_axis, max_speed, outdir, **kwargs):
        calls.append((model.omega.tolist(), list(spin_axis), max_speed, Path(outdir), kwargs))
        return Path(outdir) / "campbell.png"

    monkeypatch.setattr(campbell, "write_campbell", fake)
    argv = ["campbell", str(path), "--spin-axis", "0", "0", "1", "--max-speed", "2.5"]
    code, out, err = run_cli(capsys, *argv, "-o", str(tmp_path / "c"))
    assert code == 0, err
    code, _, err = run_cli(capsys, *argv, "--n-speeds", "7", "-o", str(tmp_path / "c"))
    assert code == 0, err
    assert calls == [
        ([1.0, 3.0, 3.0], [0.0, 0.0, 1.0], 2.5, tmp_path / "c", {}),
        ([1.0, 3.0, 3.0], [0.0, 0.0, 1.0], 2.5, tmp_path / "c", {"n_speeds": 7}),
    ]
    assert str(tmp_path / "c" / "campbell.png") in out


def test_summary_names_only_the_settings_the_method_reads(tmp_path, capsys):
    """generalized-α prints its step and ρ∞ (it reads no rtol/atol); an adaptive method
    its tolerances and no ρ∞ (which it does not read)."""
    from flexbody.core.model import write_model

    from .. import helpers

    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    for method, shown, absent in (
        ("generalized-alpha", "rho_inf", "rtol"),
        ("RK45", "rtol", "rho_inf"),
    ):
        scene = tmp_path / f"{method}.toml"
        text = helpers.SPIN_SCENE.replace("[integrator]\n", f'[integrator]\nmethod = "{method}"\n')
        assert f'method = "{method}"' in text
        scene.write_text(text)
        capsys.readouterr()
        code = main(["run", str(scene), "-o", str(tmp_path / method), "--no-plots", "--no-rebuild"])
        assert code == 0
        (line,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("method: ")]
        assert line.startswith(f"method: {method} (") and shown in line and absent not in line
