"""The layering as import contracts (import-linter, ``[tool.importlinter]`` in pyproject.toml).

dynamics never imports preprocess; the solid and structural families never import each
other nor the mixed family (preprocess.mixed, which imports both); no family imports
the build, auto fidelity, the reference or the CLI; no package has an import cycle
among its modules.  The check is import-linter's own static import graph (grimp),
not a re-implementation; a second case proves the contracts do catch a violation.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("importlinter")

REPO = Path(__file__).resolve().parents[2]


def _lint(root: Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("lint-imports")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "importlinter.cli"]
    return subprocess.run(
        [*cmd, "--no-cache", str(root / "pyproject.toml")],
        cwd=root,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        timeout=300,
    )


def test_layering_contracts_hold():
    run = _lint(REPO)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "5 kept, 0 broken" in run.stdout


def test_contracts_catch_a_family_importing_the_other_and_a_cycle(tmp_path):
    copy = tmp_path / "repo"
    for name in ("dynamics", "preprocess"):
        shutil.copytree(REPO / name, copy / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", copy / "pyproject.toml")
    with open(copy / "preprocess" / "solid" / "loads.py", "a") as f:
        f.write("\nfrom ..structural import spec as _structural_spec  # noqa\n")
    with open(copy / "preprocess" / "structural" / "mass.py", "a") as f:
        f.write("\nfrom ..mixed import spec as _mixed_spec  # noqa\n")
    with open(copy / "preprocess" / "export.py", "a") as f:
        f.write("\nfrom . import pipeline as _pipeline  # noqa\n")
    run = _lint(copy)
    assert run.returncode != 0
    assert "the element families never import each other BROKEN" in run.stdout
    assert "no import cycles between the modules of a package BROKEN" in run.stdout
    assert "never import the mixed family above them BROKEN" in run.stdout
