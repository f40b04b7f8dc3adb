"""Two bodies that overlap in space are a verdict of the run (``bodies_overlap``).

The shipped ``scenes/two_booms.toml`` (boom A 1.0 m along b1 from (0.2, 0, 0), boom B
0.6 m from 0.2 (cos 120°, sin 120°, 0) along that direction), its booms built here from
arrays (16 Euler–Bernoulli elements each, as the scene's specs) and its run cut to
0.05 s, three ways:

- as shipped: no overlap — ``bodies_overlap`` ok, the overall verdict ``valid``;
- boom B given boom A's exact position and axes (the reviewer's case): B's nodes lie on
  A's (every 5th of B's, x = 0.1875 j m, on every 3rd of A's), so the verdict is a
  warning with a gap of 0 to round-off, the overall verdict ``warnings``;
- boom B on A's axes but 3 mm across (position (0.2, 0.003, 0)): the gap is 0.003 m, by
  hand, below the allowance 1 % × 0.6 m = 0.006 m.

The answers: the gap is compared with the smallest distance between the placed nodes
computed here by brute force from the booms' node coordinates (``x = L k / 16`` in each
boom's frame, placed by hand with its position and direction), each boom's root node
left out, to 1e-12 m; the allowance with 0.01 × 0.6 m; the statuses and the overall
verdict with the rule of docs/validity.md (any warning on ``all`` → ``warnings``).
"""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from flexbody.core.model import write_model
from flexbody.dynamics.bodies_verdict import placement_checks
from flexbody.dynamics.results import run_scene, write_results
from flexbody.dynamics.scene import load_scene
from flexbody.dynamics.validity import format_verdicts
from flexbody.preprocess.spec import Material

REPO = Path(__file__).resolve().parents[2]
N_ELEMENTS = 16
LENGTHS = {"a": 1.0, "b": 0.6}
MATERIAL = Material(1.0e10, 0.3, 1000.0)
SECTION = {"A": 1.0e-3, "Iy": 1.0e-8, "Iz": 2.0e-8, "J": 2.0e-8}
SHIPPED_B = (
    "position = [-0.1, 0.17320508075688773, 0.0]\n"
    "axes = { b1 = [-0.5, 0.8660254037844386, 0.0], b2 = [-0.8660254037844386, -0.5, 0.0] }"
)
ON_A = "position = [{y}]\naxes = {{ b1 = [1.0, 0.0, 0.0], b2 = [0.0, 1.0, 0.0] }}"

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # scene.py's overlap warning


def _boom(length: float, n_modes: int):
    """A cantilever along its b1 from its root (the scene's spec, from arrays)."""
    from flexbody.preprocess.pipeline import build_from_mesh
    from flexbody.preprocess.spec import ClampSelector, ModesSpec
    from flexbody.preprocess.structural.mesh import structural_mesh_from_arrays
    from flexbody.preprocess.structural.spec import parse_groups

    x = np.linspace(0.0, length, N_ELEMENTS + 1)
    nodes = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    cells = {
        "beam": (
            1,
            {"line": np.column_stack([np.arange(N_ELEMENTS), np.arange(1, N_ELEMENTS + 1)])},
        ),
        "clamp": (0, {"point": np.array([[0]])}),
    }
    table = {
        "family": "beam",
        "material": "m",
        "theory": "euler-bernoulli",
        "section": SECTION,
        "orientation": [0, 0, 1],
        "rotary_inertia": False,
    }
    model, _, _, _ = build_from_mesh(
        structural_mesh_from_arrays(nodes, cells),
        parse_groups({"beam": table}, {"m": MATERIAL}),
        ClampSelector(),
        ModesSpec(count=n_modes),
    )
    return model


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("overlap")
    write_model(path / "boom_a.h5", _boom(LENGTHS["a"], 4))
    write_model(path / "boom_b.h5", _boom(LENGTHS["b"], 2))
    return path


def _scene(folder: Path, name: str, boom_b: str) -> Path:
    text = (REPO / "scenes" / "two_booms.toml").read_text(encoding="utf-8")
    for body in ("a", "b"):
        text = text.replace(f'model = "../out/two_booms_{body}.h5"', f'model = "boom_{body}.h5"')
        text = text.replace(f'spec = "../meshes/two_booms_{body}.toml"\n', "")
    assert SHIPPED_B in text
    text = text.replace(SHIPPED_B, boom_b).replace("duration = 2.0", "duration = 0.05")
    path = folder / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _placed_nodes(body: str, root, direction) -> np.ndarray:
    """The boom's nodes in B by hand, its root node left out (the clamp)."""
    s = np.linspace(0.0, LENGTHS[body], N_ELEMENTS + 1)[1:]
    return np.asarray(root, dtype=float) + s[:, None] * np.asarray(direction, dtype=float)


def _hand_gap(root_b, direction_b) -> float:
    a = _placed_nodes("a", [0.2, 0.0, 0.0], [1.0, 0.0, 0.0])
    b = _placed_nodes("b", root_b, direction_b)
    return float(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)))


def _run(folder: Path, name: str, boom_b: str):
    run = run_scene(load_scene(_scene(folder, name, boom_b)))
    write_results(folder / name, run)
    with h5py.File(folder / name / "results.h5") as f:
        group = f["verdicts/bodies_overlap_all"]
        stored = {key: group.attrs[key] for key in group.attrs}
        overall = f["verdicts"].attrs["overall"]
    return run, stored, overall


def _check(run):
    (check,) = [c for c in run.verdicts.checks if c.name == "bodies_overlap"]
    return check


def test_the_shipped_scene_has_no_overlap(folder):
    run, stored, overall = _run(folder, "shipped", SHIPPED_B)
    check = _check(run)
    assert check.status == "ok" and stored["status"] == "ok"
    assert run.verdicts.overall == "valid" and overall == "valid"
    c, s = math.cos(math.radians(120.0)), math.sin(math.radians(120.0))
    gap = _hand_gap([0.2 * c, 0.2 * s, 0.0], [c, s, 0.0])  # 0.4332 m, the booms' first nodes
    assert stored["gaps"][0] == pytest.approx(gap, abs=1e-12)
    assert f"nodes {gap:.4g} m apart, allowance 0.006 m" in check.message
    assert [p.decode() if isinstance(p, bytes) else p for p in stored["pairs"]] == ["boom_a,boom_b"]


def test_boom_b_on_boom_a_is_a_warning_of_the_run(folder):
    run, stored, overall = _run(folder, "same_frame", ON_A.format(y="0.2, 0.0, 0.0"))
    check = _check(run)
    assert _hand_gap([0.2, 0.0, 0.0], [1.0, 0.0, 0.0]) <= 1e-12  # B's nodes on A's
    assert check.status == "warning" and stored["status"] == "warning"
    assert stored["gaps"][0] <= 1e-12
    assert stored["allowances"][0] == pytest.approx(0.01 * 0.6, rel=1e-12)
    assert "bodies 'boom_a' and 'boom_b' overlap in space" in check.message
    assert "(0.006 m)" in check.message and "fix: " in check.message
    assert "[[bodies]] position or axes" in check.message
    assert run.verdicts.overall == "warnings" and overall == "warnings"
    lines = format_verdicts(run.verdicts, "m")
    assert lines[0].startswith("validity: warnings")
    assert any(line.startswith("  bodies_overlap [all]: WARNING: ") for line in lines)


def test_the_gap_in_the_message_is_the_placed_nodes_distance(folder):
    run, stored, _ = _run(folder, "across", ON_A.format(y="0.2, 0.003, 0.0"))
    gap = _hand_gap([0.2, 0.003, 0.0], [1.0, 0.0, 0.0])
    assert gap == pytest.approx(0.003, abs=1e-12)  # x = 0.1875 m is a node of both
    assert stored["gaps"][0] == pytest.approx(gap, abs=1e-12)
    assert "nodes 0.003 m apart away from their clamps" in _check(run).message
    assert stored["status"] == "warning"


def test_a_scene_of_one_body_has_no_placement_verdict():
    """``placement_checks`` of a bound scene without ``[[bodies]]``: none."""

    class OneBody:
        bodies = None

    assert placement_checks(OneBody()) == []


def test_a_sweep_names_the_overlap_in_its_verdicts_column(folder):
    """`flexbody sweep` carries the same verdict per grid point: boom B on boom A's frame
    at two final rates, each row's ``verdicts`` naming ``bodies_overlap`` as the run's
    summary does; the shipped placement's rows do not."""
    from flexbody.dynamics.sweep import plan_sweep, run_sweep

    for name, boom_b, overlapping in (
        ("sweep_same", ON_A.format(y="0.2, 0.0, 0.0"), True),
        ("sweep_shipped", SHIPPED_B, False),
    ):
        path = _scene(folder, name, boom_b)
        text = path.read_text(encoding="utf-8")
        start, stop = text.index("[motion]"), text.index("[integrator]")
        spin = (
            '[motion]\ntype = "spin-up"\naxis = [0.0, 0.0, 1.0]\n'
            "final_rate = 1.0\nrise_time = 1.0\n\n"
        )
        path.write_text(text[:start] + spin + text[stop:], encoding="utf-8")  # prescribed hub
        result = run_sweep(plan_sweep(path, ["motion.final_rate=1,2"]))
        for run in result.runs:
            assert ("bodies_overlap" in run.failed) is overlapping, (name, run.failed)
