"""Validity verdicts on the shipped cantilever spin-up (a coarse build of its spec).

Answers from outside the code under test: Euler–Bernoulli for the in-plane
frequency (where the conventional theory's Campbell frequency reaches zero),
the Southwell coefficient for the present theory (no crossing), and
preprocess's own direct truncation-error computation on a model built with
fewer modes.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from flexbody.cli import main
from flexbody.dynamics import validity
from flexbody.dynamics.scene import load_scene

pytestmark = pytest.mark.dolfinx  # builds a solid: needs DOLFINx

REPO = Path(__file__).resolve().parents[2]
E, RHO, LENGTH, WIDTH, HEIGHT = 2.1e11, 7850.0, 1.0, 0.02, 0.04  # meshes/cantilever.toml


def _coarse_spec(folder: Path, count: int) -> Path:
    text = (REPO / "meshes" / "cantilever.toml").read_text()
    coarse = "n_length = 20, n_width = 2, n_height = 2"
    text = text.replace("n_length = 80, n_width = 4, n_height = 4", coarse)
    assert coarse in text, "meshes/cantilever.toml changed: update this test's coarse mesh"
    script = REPO / "meshes" / "cantilever.py"
    text = text.replace('source = "cantilever.py"', f'source = "{script}"')
    text = re.sub(r"count = \d+", f"count = {count}", text)
    path = folder / f"cantilever_{count}.toml"
    path.write_text(text)
    return path


def _build(folder: Path, count: int) -> Path:
    from flexbody.preprocess.pipeline import build_model
    from flexbody.preprocess.spec import load_spec

    out = folder / f"cantilever_{count}.h5"
    build_model(load_spec(_coarse_spec(folder, count)), out, quiet=True)
    return out


def _shipped_scene(folder: Path, model: Path, n_modes: int = 6) -> Path:
    text = (REPO / "scenes" / "cantilever_spinup.toml").read_text()
    text = text.replace('model = "../out/cantilever.h5"', f'model = "{model}"')
    text = text.replace('spec = "../meshes/cantilever.toml"\n', "")
    text = re.sub(r"n_modes = \d+", f"n_modes = {n_modes}", text)
    path = folder / f"scene_{n_modes}.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    folder = tmp_path_factory.mktemp("validity_cantilever")
    return folder, {6: _build(folder, 6), 2: _build(folder, 2)}


def test_campbell_crossing_warning_on_the_shipped_spinup(models, capsys) -> None:
    folder, paths = models
    scene = load_scene(_shipped_scene(folder, paths[6]))
    peak, axis = validity.peak_spin(scene.motion, scene.duration)
    assert peak == pytest.approx(157.8, rel=1e-12) and np.allclose(axis, [0, 0, 1])
    conv = validity.campbell_check(scene.model, axis, peak, "conventional", "present")
    # Conventional in-plane stiffness ω₁² − Ω² (the mode's mass lies in the spin
    # plane, Σ E_ii = 1): zero at Ω = ω₁.  Euler–Bernoulli in-plane ω₁ =
    # 1.8751² √(E I / (ρ A L⁴)), I = h w³/12: 1 % covers the coarse mesh (+0.4 %).
    omega_eb = 1.87510**2 * np.sqrt(E * HEIGHT * WIDTH**3 / 12 / (RHO * WIDTH * HEIGHT))
    assert conv.values["crossing_speed"] == pytest.approx(omega_eb, rel=0.01)
    assert conv.values["crossing_speed"] == pytest.approx(scene.model.omega[0], rel=1e-3)
    assert conv.status == validity.STATUS_WARNING
    # present: ω² = ω₁² + (K − 1) Ω², Southwell K = 1.193 > 1: never zero
    pres = validity.campbell_check(scene.model, axis, peak, "present", "present")
    assert pres.status == validity.STATUS_OK and np.isinf(pres.values["crossing_speed"])
    # the same verdicts from the scene alone, before any run (primary first)
    before = validity.scene_campbell_checks(scene)
    assert [(c.theory, c.status) for c in before] == [
        ("present", validity.STATUS_OK),
        ("conventional", validity.STATUS_WARNING),
    ]
    # the run prints it and exits 0: only the comparison theory diverges
    code = main(
        [
            "run",
            str(scene.path),
            "-o",
            str(folder / "run"),
            "--dt",
            "5e-4",
            "--force",
            "--no-rebuild",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "campbell [conventional]: WARNING: the scene passes a Campbell zero crossing" in out
    assert "divergence [conventional]: DIVERGED" in out
    assert "divergence [present]: below the divergence threshold 10 L" in out


def test_truncation_for_fewer_modes_matches_a_build_with_fewer_modes(models) -> None:
    folder, paths = models
    six = load_scene(_shipped_scene(folder, paths[6], n_modes=2))
    verdicts = validity.assess_scene_run(six, {})
    check = next(c for c in verdicts.checks if c.name == "truncation")
    from flexbody.core.model import read_model

    two = read_model(paths[2]).build.truncation_errors
    names = list(check.values["load_sets"])
    assert names == ["D_11", "D_21", "D_12", "D_22"]  # a spin about b3 (flexbody.dynamics.pruning)
    direct = np.array([two[n] for n in names])
    # the formula is exact for an eigenvector basis; the two eigen-solves agree to ~1e-8
    np.testing.assert_allclose(check.values["errors"], direct, atol=1e-6)
    # D_11 is the axial (centrifugal) stretch: no axial mode among bending modes
    # (the first axial mode, π c / 2L ≈ 8100 rad/s, lies above all six), so all of
    # it is missed, and the verdict says so
    assert check.values["errors"][0] > 0.99
    assert check.status == validity.STATUS_WARNING and "D_11" in check.message
