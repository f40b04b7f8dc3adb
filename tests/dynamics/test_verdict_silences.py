"""Verdicts that said nothing (or "ok") where the run was outside the theory's range
(flexbody.dynamics.validity, stiffening_limit, point_snap; docs/validity.md).

The body is the classic 10 m aluminium spin-up beam of meshes/spin_beam_krb.toml
(Euler–Bernoulli, E = 7e10 Pa, ρ = 3000 kg/m³, A = 4e-4 m², 20 elements), built from
arrays here.  Independent answers:

- its first axial frequency, the clamped–free rod's ω_ax = (π/2L)√(E/ρ) = 758.77 rad/s,
  and x = (Ω/ω_ax)², ε = x/(1 − x) for one axial mode (docs/validity.md §6);
- in an Euler–Bernoulli beam along b1 axial and bending motion are uncoupled, so bending
  modes carry none of the axial centrifugal stretch (D_11's static response): its
  truncation error on them is exactly 1; D_12 and D_22 load ρ x₂ and ρ x₂ along b1, b2:
  zero on a line at x₂ = x₃ = 0, a zero static response, nothing to miss (error 0);
- a clamped node's displacement is zero by the boundary condition.
"""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from flexbody.core.model import LOAD_SET_NAMES, read_model, write_model
from flexbody.dynamics import validity
from flexbody.dynamics.results import run_scene
from flexbody.dynamics.scene import load_scene
from flexbody.dynamics.stiffening_limit import prestress_growth

E, RHO, L = 7.0e10, 3000.0, 10.0
OMEGA_AXIAL = math.pi / (2 * L) * math.sqrt(E / RHO)  # 758.77 rad/s
SECTION = {
    "section": {"A": 4.0e-4, "Iy": 2.0e-7, "Iz": 2.0e-7, "J": 4.0e-7},
    "orientation": [0.0, 0.0, 1.0],
    "rotary_inertia": False,
}


def _beam(
    n_modes: int = 8, static_correction: tuple[str, ...] = (), *, mm: bool = False, points=None
):
    """The 20-element beam along b1 clamped at O (tests/helpers.straight_beam, with the
    static correction the spec's [modes] would add); ``mm``: built in mm-t-s (length
    10000 mm, E = 7e4 MPa, ρ = 3e-9 t/mm³, A = 400 mm², I = 2e5 mm⁴)."""
    from flexbody.preprocess.pipeline import build_from_mesh
    from flexbody.preprocess.spec import ClampSelector, Material, ModesSpec
    from flexbody.preprocess.structural.mesh import structural_mesh_from_arrays
    from flexbody.preprocess.structural.spec import parse_groups

    n = 20
    length, material, section = L, Material(E, 0.3, RHO), dict(SECTION)
    if mm:
        length, material = L * 1e3, Material(E * 1e-6, 0.3, RHO * 1e-12)
        section["section"] = {"A": 400.0, "Iy": 2.0e5, "Iz": 2.0e5, "J": 4.0e5}
    x = np.linspace(0.0, length, n + 1)
    nodes = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    lines = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    cells = {"beam": (1, {"line": lines}), "clamp": (0, {"point": np.array([[0]])})}
    groups = parse_groups({"beam": {"family": "beam", "material": "m", **section}}, {"m": material})
    sets = tuple(LOAD_SET_NAMES.index(s) for s in static_correction)
    model, _, _, _ = build_from_mesh(
        structural_mesh_from_arrays(nodes, cells),
        groups,
        ClampSelector(),
        ModesSpec(count=n_modes, static_correction=sets),
        units="mm-t-s" if mm else "SI",
        output_points=points,
    )
    return model


def _spin_scene(folder: Path, rate: float, *, point=None, dt: float = 2e-5) -> Path:
    text = f"""
[scene]
name = "spin"
model = "beam.h5"
duration = 0.004

[motion]
type = "constant"
angular_velocity = [0.0, 0.0, {rate}]

[integrator]
dt = {dt}
"""
    if point is not None:
        text += f"""
[output]
second_order = false

[[output.points]]
name = "tip"
position = [{point[0]}, {point[1]}, {point[2]}]
"""
    (folder / "spin.toml").write_text(text)
    return folder / "spin.toml"


def _check(run, name: str, theory: str | None = None):
    (check,) = [c for c in run.verdicts.checks if c.name == name and theory in (None, c.theory)]
    return check


@pytest.fixture(scope="module")
def bending_beam():
    return _beam()


def test_beam_truncation_warns_and_stiffening_is_not_ok(tmp_path, bending_beam):
    """Finding 1: Ω = 500 rad/s on 8 bending modes (x = (500/758.77)² = 0.434, ε ≈ 0.77
    had the stretch been in the basis) used to read "valid": the model file lost the
    errors of D_12 and D_22 (NaN, zero responses), so the truncation check was "not
    checked" and the stiffening limit "ε = 0, ok".  Now D_11's error 1 (exact: the
    bending modes carry no stretch, to 1e-9) warns against the scene's tolerance, and
    the stiffening limit is not checked and names the fix."""
    write_model(tmp_path / "beam.h5", bending_beam)
    errors = read_model(tmp_path / "beam.h5").build.truncation_errors
    assert errors["D_11"] == pytest.approx(1.0, abs=1e-9)
    assert errors["D_12"] == 0.0 and errors["D_22"] == 0.0  # zero responses: nothing missed

    # a file of the earlier writer (NaN for the zero responses, no marker) reads the same
    old = tmp_path / "old.h5"
    write_model(old, bending_beam)
    with h5py.File(old, "r+") as f:
        del f["/build"].attrs["truncation_errors_nan"]
        stored = f["/build/truncation_errors"][()]
        stored[stored == 0.0] = np.nan
        f["/build/truncation_errors"][...] = stored
    assert read_model(old).build.truncation_errors == errors

    x = (500.0 / OMEGA_AXIAL) ** 2
    assert x / (1 - x) == pytest.approx(0.7675, abs=1e-4)  # what the missing limit hides
    run = run_scene(load_scene(_spin_scene(tmp_path, 500.0)))
    truncation = _check(run, "truncation")
    assert truncation.status == validity.STATUS_WARNING
    assert "load set(s) D_11 " in truncation.message and "static_correction" in truncation.message
    assert truncation.values["tolerance"] == run.scene.tolerance
    limit = _check(run, "stiffening_limit")
    assert limit.status == validity.STATUS_UNCHECKED
    assert "ε = 0" not in limit.message
    assert 'static_correction = ["D_11"]' in limit.message and "more modes" in limit.message
    assert run.verdicts.overall == "warnings"


def test_no_mode_carrying_stretch_is_not_checked_rather_than_zero(bending_beam):
    """Finding 1, second half: a spin about the beam's own axis b1 loads D_22 and D_33,
    both zero on the line (error 0), and no axial mode: ε is not measured, so "not
    checked", never ε = 0."""
    growth = prestress_growth(bending_beam, [1.0, 0.0, 0.0], 100.0)
    assert not growth.judged
    assert "no mode of the model carries centrifugal stretch" in growth.message(0.01, "rad/s")
    assert "static_correction" in growth.message(0.01, "rad/s")


def test_point_on_the_clamp_warns_with_the_unit(tmp_path):
    """Finding 2: the beam built in mm-t-s (length 10000) with the scene's tip at
    (10, 0, 0) — metres, a unit slip — snapped onto the clamp node 10 mm away and printed
    0 for the whole run while the verdicts said valid.  The clamped node's displacement
    is zero by the boundary condition (exactly 0 here); the point_snap verdict warns,
    naming the point, the clamp and the model's unit."""
    model = _beam(mm=True)
    assert model.omega[0] == pytest.approx(3.80, rel=2e-3)  # the same beam: ω₁ in rad/s
    write_model(tmp_path / "beam.h5", model)
    run = run_scene(load_scene(_spin_scene(tmp_path, 4.0, point=(10.0, 0.0, 0.0), dt=1e-3)))
    assert run.scene.points[0].node_index == 0 and run.scene.points[0].distance == 10.0
    peak = np.abs(run.runs["present"].point_displacement).max()
    assert peak == 0.0  # the boundary condition, not a result
    snap = _check(run, "point_snap")
    assert snap.status == validity.STATUS_WARNING
    assert list(snap.values["clamped_points"]) == ["tip"]
    assert "tip (requested (10, 0, 0), snapped to node 0, 10 mm away)" in snap.message
    assert "on the clamp" in snap.message and "zero by the boundary condition" in snap.message
    assert "give positions off the clamp" in snap.message and "the model's unit is mm" in (
        snap.message
    )
    assert run.verdicts.overall == "warnings"


def test_root_stress_point_on_the_clamp_is_not_warned(tmp_path):
    """Finding 2, the other side: a point on the clamp where the model holds stress shapes
    is the root-stress point of a cantilever (its largest stress), a result; only its
    displacement is zero (exactly, the boundary condition).  Said, not warned."""
    write_model(tmp_path / "beam.h5", _beam(points=np.zeros((1, 3))))
    run = run_scene(load_scene(_spin_scene(tmp_path, 4.0, point=(0.0, 0.0, 0.0), dt=1e-3)))
    assert np.abs(run.runs["present"].point_displacement).max() == 0.0
    snap = _check(run, "point_snap")
    assert snap.status == validity.STATUS_OK and list(snap.values["clamped_points"]) == []
    assert "tip (requested (0, 0, 0), snapped to node 0, 0 m away)" in snap.message
    assert "their stress is a result" in snap.message


@pytest.fixture(scope="module")
def corrected_beam():
    """8 bending modes + D_11's static response (the stretch, Rayleigh frequency ≈ ω_ax)."""
    return _beam(static_correction=("D_11",))


@pytest.mark.parametrize("ratio", [0.3, 500.0 / OMEGA_AXIAL, 0.8])
def test_stiffening_limit_below_the_axial_frequency(corrected_beam, ratio):
    """ε = x/(1 − x), x = (Ω/ω_ax)², within 1 %: the stretch's Rayleigh frequency on
    the 20-element beam is 759.45 rad/s, 0.09 % above ω_ax, so x is 0.18 % low and ε off by
    0.18 %/(1 − x): 0.2 % at 0.3 ω_ax, 0.5 % at 0.8 ω_ax; ω_c within 0.2 % of ω_ax."""
    growth = prestress_growth(corrected_beam, [0, 0, 1], ratio * OMEGA_AXIAL)
    assert growth.growth == pytest.approx(ratio**2 / (1 - ratio**2), rel=0.01)
    assert growth.stretch_frequency == pytest.approx(OMEGA_AXIAL, rel=2e-3)


@pytest.mark.parametrize("ratio", [1.001, 1000.0 / OMEGA_AXIAL, 2.0])
def test_spin_at_or_above_the_axial_frequency_warns(tmp_path, corrected_beam, ratio):
    """Finding 3: at Ω = 1000 rad/s (Ω/ω_ax = 1.32) the check said "ε = 0, within the
    tolerance" because it left out the modes with x ≥ 1.  At and past ω_ax the rotating
    rod's prestress growth 2(sec kL − 1)/(kL)² has passed its pole: ε unbounded, a
    warning that names ω_c (= ω_ax, 0.2 %) and the fix.  1.001 ω_ax: just past the
    model's stretch frequency (its Rayleigh value, 0.09 % above ω_ax)."""
    spin = ratio * OMEGA_AXIAL
    growth = prestress_growth(corrected_beam, [0, 0, 1], spin)
    assert growth.judged and growth.growth == np.inf
    assert growth.stretch_frequency == pytest.approx(OMEGA_AXIAL, rel=2e-3)
    text = growth.message(0.01, "rad/s")
    assert "unbounded" in text and "at or above the frequency" in text
    assert "keep Ω below √(tolerance) × ω_c" in text
    if ratio != 1000.0 / OMEGA_AXIAL:
        return
    write_model(tmp_path / "beam.h5", corrected_beam)
    run = run_scene(load_scene(_spin_scene(tmp_path, 1000.0)))
    limit = _check(run, "stiffening_limit")
    assert limit.status == validity.STATUS_WARNING
    assert limit.values["prestress_growth"] == np.inf
    assert run.verdicts.overall == "warnings"


def test_divergence_ok_does_not_say_bounded():
    """Finding 4: an exponentially growing response still below 10 L at the end of the run
    was called "bounded".  q = 0.01 L e^{t/τ} over 0 ≤ t ≤ 5τ reaches 0.01 e⁵ = 1.48 L:
    below the threshold, so ok (status and values keys unchanged), but the message says
    what was checked, and names the Campbell warning where there is one."""
    t = np.linspace(0.0, 5.0, 501)
    deflection = 0.01 * L * np.exp(t)
    campbell = validity.Check("campbell", "conventional", validity.STATUS_WARNING, "crossing")
    plain = validity.divergence_check(t, deflection, L, "conventional", "conventional")
    check = validity.divergence_check(
        t, deflection, L, "conventional", "conventional", campbell=campbell
    )
    for c in (plain, check):
        assert c.name == "divergence" and c.status == validity.STATUS_OK
        assert set(c.values) == {
            "left_scale_time",
            "nonfinite_time",
            "peak_finite_deflection",
            "threshold",
        }
        assert c.values["peak_finite_deflection"] == pytest.approx(0.01 * L * math.exp(5.0))
        assert not c.message.startswith("bounded")
        assert "below the divergence threshold 10 L: largest deflection 14.84 = 1.48 L" in (
            c.message
        )
    assert "campbell" not in plain.message.lower()
    assert "the Campbell check warns" in check.message and "may be growing" in check.message
