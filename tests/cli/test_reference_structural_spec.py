"""``flexbody reference`` on a scene whose spec has ``[groups]`` (beams, shells, masses)
says what the command supports — the full-order solid FE only (docs/reference.md,
"Limits") — instead of a meshing error about missing volumes, and writes nothing.

The expected words come from docs/reference.md's limits, not from the code under test;
the checks are exact substring matches (no tolerance applies).  Nothing here needs the
FE stack: the refusal comes before any meshing.
"""

from __future__ import annotations

import pytest

from flexbody.cli import main


@pytest.mark.parametrize(
    ("scene", "spec", "groups"),
    [
        ("fig6_beam_spinup", "fig6_beam.toml", ["boom (beam)"]),
        ("fig7_plate_spinup", "fig7_plate.toml", ["plate (shell)"]),
        ("antenna_mixed_spinup", "antenna_mixed.toml", ["rim (beam)", "hub (mass)"]),
    ],
)
def test_a_structural_spec_is_refused_with_what_reference_supports(
    tmp_path, monkeypatch, capsys, scene, spec, groups
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["reference", scene, "-o", "ref"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("flexbody: error: ") and f"{spec}: [groups] " in line
    assert all(g in line for g in groups)
    assert "full-order nonlinear FE of solid bodies only" in line
    assert "fix: give the scene a solid spec" in line
    assert "no volumes" not in line and "for shells use the shell" not in line
    assert not (tmp_path / "ref").exists()
