"""A model stale against its spec is used as it is by ``run --no-rebuild`` and ``sweep``,
with a warning naming the spec, the model and the fix.

The classic 10 m spin-up beam (meshes/spin_beam_krb.toml, a structural beam: built in
about a second).  The model used is the old one: its ω₁ stays the closed form
1.8751² √(EI/(ρ A L⁴)) = 3.798 rad/s of the old modulus (E × 0.1 would give 1.201), to
1e-3 (the 20-element beam's discretization error is 1e-5).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from flexbody.core.model import read_model

REPO = Path(__file__).resolve().parents[2]
SCENE = """
[scene]
name = "beam"
model = "beam.h5"
spec = "beam.toml"
duration = 1.0
[motion]
type = "spin-up"
axis = [0.0, 0.0, 1.0]
final_rate = 1.0
rise_time = 0.5
[integrator]
dt = 0.002
[[output.points]]
name = "tip"
position = [10.0, 0.0, 0.0]
"""


def flexbody(*argv, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "flexbody", *map(str, argv)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )


def omega_1(modulus: float) -> float:
    """First bending frequency of the clamped-free Euler–Bernoulli beam [rad/s]."""
    return 1.8751041**2 * math.sqrt(modulus * 2.0e-7 / (3000.0 * 4.0e-4 * 10.0**4))


@pytest.fixture
def beam(tmp_path: Path) -> Path:
    (tmp_path / "beam.toml").write_text((REPO / "meshes" / "spin_beam_krb.toml").read_text())
    (tmp_path / "spin_beam.py").write_bytes((REPO / "meshes" / "spin_beam.py").read_bytes())
    (tmp_path / "scene.toml").write_text(SCENE)
    built = flexbody("run", "scene.toml", "-o", "first", "--no-plots", cwd=tmp_path)
    assert built.returncode == 0, built.stderr
    return tmp_path


def test_fresh_model_is_not_warned(beam: Path) -> None:
    done = flexbody("run", "scene.toml", "-o", "o", "--no-rebuild", "--no-plots", cwd=beam)
    assert done.returncode == 0, done.stderr
    assert "stale" not in done.stderr


def test_changed_spec_is_warned_by_no_rebuild_and_sweep(beam: Path) -> None:
    spec = beam / "beam.toml"
    spec.write_text(spec.read_text().replace("E = 7.0e10", "E = 7.0e9"))
    model = beam / "beam.h5"
    expected = (
        f"flexbody: warning: model {model} is stale against its spec {spec} ({spec} changed); "
        "{who} uses it as it is; fix: `flexbody run "
    )
    run = flexbody("run", "scene.toml", "-o", "o", "--no-rebuild", "--no-plots", cwd=beam)
    assert run.returncode == 0, run.stderr
    assert expected.format(who="--no-rebuild") in run.stderr
    assert f"(or `flexbody build {spec} -o {model}`)" in run.stderr
    assert run.stderr.count("is stale") == 1
    sweep = flexbody(
        "sweep", "scene.toml", "--vary", "motion.final_rate=1,2", "-o", "s", "--no-plots", cwd=beam
    )
    assert sweep.returncode == 0, sweep.stderr
    assert expected.format(who="flexbody sweep") in sweep.stderr
    # the old model was used: ω₁ of the old modulus
    assert read_model(model).omega[0] == pytest.approx(omega_1(7.0e10), rel=1e-3)
    assert abs(omega_1(7.0e9) - read_model(model).omega[0]) > 1.0
    rebuilt = flexbody("run", "scene.toml", "-o", "o2", "--no-plots", cwd=beam)
    assert rebuilt.returncode == 0 and "changed)" in rebuilt.stderr
    assert read_model(model).omega[0] == pytest.approx(omega_1(7.0e9), rel=1e-3)
    again = flexbody("run", "scene.toml", "-o", "o3", "--no-rebuild", "--no-plots", cwd=beam)
    assert again.returncode == 0 and "stale" not in again.stderr
