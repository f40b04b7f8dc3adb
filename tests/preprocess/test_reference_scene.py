"""`flexbody reference`: same scene, same file format as `flexbody run`, and the
full-order truth agrees with the reduced model at small amplitude.

Scene: a 1 m steel cantilever (10×2×2 P2 hexahedra, 1575 DOFs) spun up about b3 by
Eq. 1 to Ω = 0.3 ω₁ in T = 4 periods of mode 1.  At this amplitude (tip ~1e-4 m,
1e-4 of the length) geometric nonlinearity beyond first order is negligible, so the
reduced model with motion stiffness (6 modes) and the nonlinear FE (an independent
model on the same mesh) agree to the two time integrations' and the truncation's
accuracy: measured 0.038 % of the peak; tolerance 0.2 %.

This is the reference command's check (same scene file, same result format), not the
motion-stiffness check: at 0.3 ω₁ the motion stiffness is ~9 % of the stiffness, so
even S⁽ᵏ⁾ × 0.9 moves the answer by only 0.54 % (× 0.7: 1.6 %, none: 5.6 %), which the
0.2 % still catches but a looser bound would not.  The check of the present theory
against the full-order FE where the motion stiffness decides the answer is the
benchmark test at Ω = 1.5 ω₁ (tests/benchmarks/test_benchmarks_run.py::
test_accuracy_speed_quick_present_within_3_percent_conventional_diverges, in the suite).
"""

from __future__ import annotations

import csv
from pathlib import Path

import h5py
import numpy as np
import pytest

pytestmark = pytest.mark.dolfinx  # builds a solid: needs DOLFINx

REPO = Path(__file__).resolve().parents[2]

SPEC = """
[model]
name = "small_cantilever"
[geometry]
source = "{repo}/meshes/cantilever.py"
parameters = {{ n_length = 10, n_width = 2, n_height = 2, hex = true }}
[mesh]
order = 2
element = "hex"
[materials.body]
E = 2.1e11
nu = 0.3
rho = 7850.0
[modes]
count = 6
"""

SCENE = """
[scene]
name = "small_spinup"
model = "model.h5"
spec = "spec.toml"
duration = {duration}
n_modes = 6
motion_stiffness = true
[motion]
type = "spin-up"
axis = [0.0, 0.0, 1.0]
final_rate = {rate}
rise_time = {rise}
[integrator]
method = "generalized-alpha"
dt = {dt}
rho_inf = 1.0
[[output.points]]
name = "tip"
position = [1.0, 0.0, 0.0]
"""


def test_reference_matches_reduced_model_and_writes_dynamics_format(tmp_path):
    from flexbody.cli import main as dynamics_main
    from flexbody.cli import main as preprocess_main

    (tmp_path / "spec.toml").write_text(SPEC.format(repo=REPO))
    assert (
        preprocess_main(
            ["build", str(tmp_path / "spec.toml"), "-o", str(tmp_path / "model.h5"), "-q"]
        )
        == 0
    )
    with h5py.File(tmp_path / "model.h5") as f:
        omega1 = float(f["/modes/omega"][0])
    period = 2 * np.pi / omega1
    scene = tmp_path / "scene.toml"
    scene.write_text(
        SCENE.format(duration=6 * period, rate=0.3 * omega1, rise=4 * period, dt=period / 60)
    )
    # dt = T1/60 gives mode 6 (≈ 35 ω1) under 2 steps per period: below the resolution
    # limit (issue 19 item 4), hence --force; the slow spin-up drives the high modes only
    # quasi-statically, which is why the reduced model still matches the reference
    assert (
        dynamics_main(
            ["run", str(scene), "-o", str(tmp_path / "reduced"), "--force", "--no-rebuild"]
        )
        == 0
    )
    # the reference checks the scene's dt against the same limit (and takes --force alike)
    assert preprocess_main(["reference", str(scene), "-o", str(tmp_path / "full"), "--force"]) == 0

    rows = list(csv.reader((tmp_path / "full" / "results.csv").open()))
    stress_columns = [f"tip_{c}" for c in ("s11", "s22", "s33", "s23", "s13", "s12", "mises")]
    assert rows[0] == ["t", "tip_x", "tip_y", "tip_z", *stress_columns]
    full = np.array(rows[1:], dtype=float)[:, :4]
    reduced = np.loadtxt(tmp_path / "reduced" / "results.csv", delimiter=",", skiprows=1)
    with h5py.File(tmp_path / "full" / "results.h5") as f:
        assert f["full_order/point_displacement"].shape == (full.shape[0], 1, 3)
    # compare b2 (in-plane) tip displacement on the reference's time grid
    u_ref = full[:, 2]
    u_red = np.interp(full[:, 0], reduced[:, 0], reduced[:, 2])
    peak = np.abs(u_ref).max()
    assert peak > 0
    assert np.abs(u_red - u_ref).max() < 0.002 * peak
