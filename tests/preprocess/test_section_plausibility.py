"""Beam sections and shell thicknesses in the wrong length unit are warned of, with the
numbers, the likely slip and the fix (:mod:`flexbody.preprocess.section_checks`).

Expected numbers are computed by hand here from the spec's values (√(I/A), t/b) or from
closed forms outside the code under test:

- the reviewer's beam (10 m, A = 400, I = 2e5 typed in an SI spec): r = √(2e5/400) =
  22.36 m, L/r = 0.447, and the mm slip undone (A × 1e-6, I × 1e-12) gives r = 0.02236 m,
  L/r = 447;
- the Fig. 7 plate (72 × 48 in) with thickness = 100: t/b = 100/48 = 2.08, and the mm slip
  undone (× 1/25.4) gives t/b = 0.082;
- the Euler–Bernoulli shear estimate against the exact shear-deformable frequency of a
  pinned–pinned span, ω_T/ω_EB = 1/√(1 + (π r/L)² E/(k G)) (Timoshenko & Young, *Vibration
  Problems in Engineering*, the rotary-inertia-free root): the estimate is its first-order
  expansion, so the two agree to within δ/2 relative (tolerance δ);
- r ≤ depth/2 for any section (Popoviciu's variance bound), checked on the spec's own
  tube and rectangle formulas against r = h/√12 (rectangle) and √(D² + d²)/4 (tube), rel
  1e-12 (floating point).

Printed values are compared at the 3-4 significant digits the message prints.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from flexbody.cli import main
from flexbody.preprocess import family
from flexbody.preprocess.section_checks import (
    BEAM_MIN_SLENDERNESS,
    SHEAR_ERROR_LIMIT,
    beam_problems,
    beam_shear_error,
    group_extent,
    in_plane_size,
    section_warnings,
    shell_problems,
    shell_shear_error,
)
from flexbody.preprocess.spec import load_spec
from flexbody.preprocess.structural.spec import parse_groups, section_properties

MESHES = Path(__file__).resolve().parents[2] / "meshes"
#: The message's mark of a section or thickness warning of a spec group.
_MARK = ("(beam): ", "(shell): ", "(membrane): ")


def _beam_spec(tmp_path: Path, section: str, length: float = 10.0, theory: str = "timoshenko"):
    text = f"""
[model]
name = "slip"
units = "SI"
[geometry]
source = "{MESHES / "spin_beam.py"}"
parameters = {{ length = {length}, n_elements = 10 }}
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0
[groups.boom]
family = "beam"
theory = "{theory}"
section = {section}
material = "steel"
[clamp]
group = "clamp"
[modes]
count = 3
"""
    path = tmp_path / "beam.toml"
    path.write_text(text)
    return path


def _plate_spec(tmp_path: Path, thickness: float) -> Path:
    text = (MESHES / "fig7_plate.toml").read_text()
    text = text.replace('source = "spin_plate.py"', f'source = "{MESHES / "spin_plate.py"}"')
    text = text.replace("thickness = 0.1", f"thickness = {thickness}")
    path = tmp_path / "plate.toml"
    path.write_text(text)
    return path


def _build_warnings(spec: Path, tmp_path: Path) -> list[str]:
    """The section warnings of ``flexbody build SPEC`` (which must succeed)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["build", str(spec), "-o", str(tmp_path / "m.h5")]) == 0
    return [str(w.message) for w in caught if any(m in str(w.message) for m in _MARK)]


def test_bad_the_reviewers_mm_beam_warns_with_the_slip_and_its_undoing(tmp_path) -> None:
    spec = _beam_spec(tmp_path, "{ A = 400.0, Iy = 2.0e5, Iz = 2.0e5, J = 4.0e5 }")
    (line,) = _build_warnings(spec, tmp_path)
    assert line.startswith(f"{spec}: [groups.boom] (beam): slenderness L/r = 0.447 ")
    assert "r = √(I/A) = 22.36" in line and "L = 10," in line
    assert "√A = 20 exceeds the group's extent L = 10" in line
    assert "likely the section (A, Iy, Iz, J, Ip" in line and "in mm typed as m" in line
    assert "multiply A by 1e-06, Iy, Iz, J, Ip by 1e-12" in line
    # the slip undone is the SI section of the same beam: r = 0.02236 m, L/r = 447
    spec = _beam_spec(tmp_path, "{ A = 4.0e-4, Iy = 2.0e-7, Iz = 2.0e-7, J = 4.0e-7 }")
    assert _build_warnings(spec, tmp_path) == []


def test_bad_a_tube_in_mm_warns_for_its_dimensions(tmp_path) -> None:
    # fig6's tube typed in mm (63.5, 2.54) on a 10 m beam: r = √(D² + d²)/4 = 43.9 m
    spec = _beam_spec(tmp_path, '{ type = "tube", outer_diameter = 63.5, wall = 2.54 }')
    (line,) = _build_warnings(spec, tmp_path)
    radius = math.hypot(63.5, 63.5 - 2 * 2.54) / 4
    assert f"r = √(I/A) = {radius:.4g}" in line and f"L/r = {10 / radius:.3g} " in line
    assert "or a tube's or rectangle's dimensions by 0.001" in line


def test_bad_mixed_units_of_a_and_i_warn_by_the_polar_bound(tmp_path) -> None:
    # A in mm² (400), I in m⁴ (2e-7): Iy + Iz = 4e-7 against A²/(2π) = 25465, 6.4e10× below
    spec = _beam_spec(tmp_path, "{ A = 400.0, Iy = 2.0e-7, Iz = 2.0e-7, J = 4.0e-7 }")
    (line,) = _build_warnings(spec, tmp_path)
    assert f"is {400.0**2 / (2 * math.pi) / 4e-7:.3g}× below A²/(2π) = 2.546e+04" in line
    assert "A and I seem to be in different units" in line


def test_bad_a_stubby_euler_bernoulli_beam_warns_and_a_timoshenko_one_does_not(tmp_path):
    # rectangle 0.3 × 0.3 on 1 m: r = 0.3/√12 = 0.0866, L/r = 11.5; Cowper's k for ν = 0.3
    # is 10(1.3)/(12 + 3.3) = 0.8497, δ = ½ (π/11.5)² 2.6/0.8497 = 11 % > 10 %
    section = '{ type = "rectangle", width = 0.3, height = 0.3 }'
    spec = _beam_spec(tmp_path, section, length=1.0, theory="euler-bernoulli")
    (line,) = _build_warnings(spec, tmp_path)
    assert "L/r = 11.5 " in line and "about 11 % too high" in line
    assert 'use theory = "timoshenko"' in line
    spec = _beam_spec(tmp_path, section, length=1.0, theory="timoshenko")
    assert _build_warnings(spec, tmp_path) == []


def test_bad_the_fig7_plate_100_thick_warns_and_names_mm(tmp_path) -> None:
    spec = _plate_spec(tmp_path, 100.0)
    (line,) = _build_warnings(spec, tmp_path)
    assert line.startswith(f"{spec}: [groups.plate] (shell): thickness t = 100 exceeds b = 48")
    assert "(t/b = 2.08)" in line and "no shell theory describes" in line
    assert f"in mm typed as in: multiply the thickness by {1 / 25.4:.4g}" in line
    assert _build_warnings(_plate_spec(tmp_path, 0.1), tmp_path) == []


def test_bad_a_thick_plate_warns_as_a_shell_not_as_a_membrane(tmp_path) -> None:
    # t/b = 15/48 = 0.3125: δ = (π²/24) 0.3125² 2.6/(0.91 · 5/6) = 0.138 > 10 % (shells);
    # a membrane has no bending, so only t > b would warn it
    (line,) = _build_warnings(_plate_spec(tmp_path, 15.0), tmp_path)
    assert "(t/b = 0.312)" in line and "about 14 % too high" in line
    assert shell_problems(48.0, 15.0, family="membrane", thin=False) == []
    (clause,) = shell_problems(48.0, 60.0, family="membrane", thin=False)
    assert "t/b = 1.25" in clause and "no membrane theory" in clause


@pytest.mark.parametrize(
    "name",
    [
        "fig6_beam",
        "fig7_plate",
        "spin_beam_krb",
        "two_booms_a",
        "two_booms_b",
        # a mixed body (shell reflector on a solid hub): its mesh goes through DOLFINx
        pytest.param("antenna_shell_reflector", marks=pytest.mark.dolfinx),
    ],
)
def test_the_shipped_structural_specs_do_not_warn(name: str) -> None:
    spec = load_spec(MESHES / f"{name}.toml")
    body = family.mesh_of(spec)
    mesh = getattr(body, "structure", body)  # a mixed body's structure
    groups = parse_groups(spec.groups, spec.materials, spec.spec_path)
    cells = {n: np.concatenate([c.ravel() for c in mesh.groups[n].cells.values()]) for n in groups}
    assert section_warnings(groups, mesh.nodes, cells, spec.units, name) == []


def test_euler_bernoulli_estimate_matches_the_exact_pinned_span() -> None:
    nu, k = 0.3, 0.85
    e_over_kg = 2 * (1 + nu) / k
    for slenderness in (8.0, 12.0, 20.0, 50.0):
        delta = beam_shear_error(slenderness, nu, k)
        exact = math.sqrt(1 + (math.pi / slenderness) ** 2 * e_over_kg) - 1  # ω_EB/ω_T − 1
        assert abs(delta - exact) <= delta * exact
    # the threshold: L/r = π √(E/(kG) / (2 · 0.1)) = 12.3 for ν = 0.3, k = 0.85
    limit = math.pi * math.sqrt(e_over_kg / (2 * SHEAR_ERROR_LIMIT))
    assert limit == pytest.approx(12.29, abs=0.01)
    assert beam_shear_error(limit, nu, k) == pytest.approx(SHEAR_ERROR_LIMIT, rel=1e-12)


def test_kirchhoff_estimate_matches_the_exact_plate_strip() -> None:
    nu = 0.3
    for ratio in (0.05, 0.15, 0.27):
        delta = shell_shear_error(ratio, nu)
        term = (math.pi * ratio) ** 2 / 12 * 2 * (1 + nu) / ((1 - nu**2) * 5 / 6)
        exact = math.sqrt(1 + term) - 1
        assert abs(delta - exact) <= delta * exact


def test_the_radius_of_gyration_is_at_most_half_the_depth() -> None:
    """The bound behind L/r < 2 (Popoviciu): r ≤ h/2 for the spec's sections."""
    for width, height in ((0.1, 0.3), (0.3, 0.1), (0.2, 0.2)):
        sec = section_properties({"type": "rectangle", "width": width, "height": height}, 0.3, "")
        r_y = math.sqrt(sec.second_moment_y / sec.area)  # bending about y: depth = height
        assert r_y == pytest.approx(height / math.sqrt(12), rel=1e-12) and r_y <= height / 2
    for wall in (0.001, 0.01, 0.025):
        sec = section_properties({"type": "tube", "outer_diameter": 0.05, "wall": wall}, 0.3, "")
        r = math.sqrt(sec.second_moment_y / sec.area)
        assert r == pytest.approx(math.hypot(0.05, 0.05 - 2 * wall) / 4, rel=1e-12)
        assert r <= 0.05 / 2
    assert BEAM_MIN_SLENDERNESS == 2.0


def test_a_rod_is_checked_by_its_area_only() -> None:
    # A = 400 on 10 long: √A = 20 > 10; I = 0 (a rod) gives no slenderness clause
    (clause,) = beam_problems(10.0, 400.0, (0.0, 0.0), bending=False)
    assert clause.startswith("√A = 20 exceeds the group's extent L = 10")
    assert beam_problems(10.0, 4e-4, (0.0, 0.0), bending=False) == []


def test_extents_of_a_rotated_plate_and_a_line() -> None:
    # a 72 × 48 plate turned 30° about z and tilted: its smaller in-plane size stays 48
    x, y = np.meshgrid(np.linspace(0, 72, 7), np.linspace(0, 48, 5))
    flat = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    c, s = math.cos(0.5236), math.sin(0.5236)
    turn = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, c, -s], [0, s, c]]
    )
    assert in_plane_size(flat @ turn.T) == pytest.approx(48.0, rel=1e-9)
    assert group_extent(np.array([[0, 0, 0], [3.0, 4.0, 0]])) == pytest.approx(5.0, rel=1e-15)
    assert shell_problems(48.0, 0.1) == []


def _deck(tmp_path: Path, bulk: list[str]) -> Path:
    text = "\n".join(
        ["SOL 103", "CEND", "METHOD = 1", "SPC = 1", "BEGIN BULK", *bulk, "ENDDATA", ""]
    )
    path = tmp_path / "deck.bdf"
    path.write_text(text)
    return path


def _deck_warnings(deck: Path) -> list[str]:
    from flexbody.preprocess.nastran import build_deck_model

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        build_deck_model(deck, None, quiet=True, n_modes=1)
    return [str(w.message) for w in caught if "deck.bdf:" in str(w.message)]


def _bar_deck(tmp_path: Path, area: float, inertia: float) -> Path:
    # a 1 m cantilever of 4 CBARs (grids 1-5 along x, grid 1 held)
    bulk = [f"GRID,{i + 1},,{0.25 * i},0.0,0.0" for i in range(5)]
    bulk += [f"CBAR,{e + 1},1,{e + 1},{e + 2},0.0,1.0,0.0" for e in range(4)]
    bulk += [
        f"PBAR,1,1,{area!r},{inertia!r},{inertia!r},{2 * inertia!r}",
        "MAT1,1,7.0e10,,0.3,2700.0",
        "SPC1,1,123456,1",
        "EIGRL,1,,,2",
    ]
    return _deck(tmp_path, bulk)


def test_bad_a_pbar_in_mm_in_a_metre_deck_warns_naming_the_card(tmp_path) -> None:
    pytest.importorskip("pyNastran")
    # A = 100 (mm²), I = 1e4 (mm⁴) on 1 m: r = √(1e4/100) = 10, L/r = 0.1; √A = 10 > 1
    (line,) = _deck_warnings(_bar_deck(tmp_path, 100.0, 1.0e4))
    assert line.startswith("deck.bdf:") and ": PBAR 1 (4 CBAR): slenderness L/r = 0.1 " in line
    assert "r = √(I/A) = 10)" in line and "√A = 10 exceeds the member's extent L = 1" in line
    assert "check that the section (A, I1, I2, J or the dimensions) is in the length unit" in line
    # in metres (A = 1e-4, I = 1e-8): r = 0.01, L/r = 100
    assert _deck_warnings(_bar_deck(tmp_path, 1.0e-4, 1.0e-8)) == []


def test_bad_a_pshell_thicker_than_its_strip_warns(tmp_path) -> None:
    pytest.importorskip("pyNastran")
    # a 1 × 0.25 strip of 4 CQUAD4s: T = 0.5 gives t/b = 0.5/0.25 = 2; T = 0.01 passes
    bulk = [f"GRID,{1 + i + 5 * j},,{0.25 * i},{0.25 * j},0.0" for j in range(2) for i in range(5)]
    bulk += [f"CQUAD4,{e + 1},1,{e + 1},{e + 2},{e + 7},{e + 6}" for e in range(4)]
    bulk += ["MAT1,1,7.0e10,,0.3,2700.0", "SPC1,1,123456,1,6", "EIGRL,1,,,2"]
    (line,) = _deck_warnings(_deck(tmp_path, [*bulk, "PSHELL,1,1,0.5,1,,1"]))
    assert ": PSHELL 1 (4 CQUAD4): thickness t = 0.5 exceeds b = 0.25" in line
    assert "(t/b = 2)" in line
    assert _deck_warnings(_deck(tmp_path, [*bulk, "PSHELL,1,1,0.01,1,,1"])) == []
