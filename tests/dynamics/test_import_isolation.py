"""`flexbody.dynamics` must work without the FE stack: no dolfinx, petsc4py, gmsh.

A subprocess installs a meta-path finder that raises ImportError for the FE
packages (and for `flexbody.preprocess`, which dynamics must never depend on), then
imports `flexbody.dynamics` and every one of its submodules (and checks that the
command layer `flexbody.cli` was not imported by them), runs `python -m flexbody --help`
and a simulate-only `flexbody run`.
"""

from __future__ import annotations

import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

import flexbody.dynamics

BLOCKED = (
    "dolfinx",
    "petsc4py",
    "slepc4py",
    "gmsh",
    "ufl",
    "basix",
    "ffcx",
    "mpi4py",
    "flexbody.preprocess",
)
REQUIRED = ("scene", "results", "simulate", "plotting", "report", "motion")

BLOCKER = textwrap.dedent(
    f"""
    import sys

    BLOCKED = {BLOCKED!r}

    class Blocker:
        def find_spec(self, name, path=None, target=None):
            if any(name == b or name.startswith(b + ".") for b in BLOCKED):
                raise ImportError(f"{{name}} is blocked by test_import_isolation")
            return None

    sys.meta_path.insert(0, Blocker())
    for name in list(sys.modules):
        if any(name == b or name.startswith(b + ".") for b in BLOCKED):
            sys.modules.pop(name, None)
    """
)


def _run(code: str) -> subprocess.CompletedProcess[str]:
    repo = Path(flexbody.dynamics.__file__).resolve().parents[2]
    return subprocess.run(
        [sys.executable, "-c", BLOCKER + textwrap.dedent(code)],
        cwd=repo,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_blocker_really_blocks() -> None:
    proc = _run(
        """
        try:
            import gmsh
        except ImportError as exc:
            assert "blocked" in str(exc), exc
        else:
            raise SystemExit("gmsh imported despite the blocker")
        """
    )
    assert proc.returncode == 0, proc.stderr


def test_dynamics_and_all_submodules_import_without_fe_stack() -> None:
    submodules = sorted(m.name for m in pkgutil.iter_modules(flexbody.dynamics.__path__))
    missing = sorted(set(REQUIRED) - set(submodules))
    assert not missing, f"dynamics lacks modules {missing}"
    proc = _run(
        f"""
        import importlib
        import flexbody.dynamics
        for name in {submodules!r}:
            if name != "__main__":
                importlib.import_module("flexbody.dynamics." + name)
        leaked = [m for m in sys.modules
                  if any(m == b or m.startswith(b + ".") for b in (*BLOCKED, "flexbody.cli"))]
        assert not leaked, leaked
        print("imported", len({submodules!r}))
        """
    )
    assert proc.returncode == 0, proc.stderr
    assert "imported" in proc.stdout


def test_flexbody_help_without_fe_stack() -> None:
    proc = _run(
        """
        import runpy
        sys.argv = ["flexbody", "--help"]
        try:
            runpy.run_module("flexbody", run_name="__main__", alter_sys=True)
        except SystemExit as exc:
            assert exc.code in (0, None), exc.code
        else:
            raise AssertionError("--help did not exit")
        """
    )
    assert proc.returncode == 0, proc.stderr
    for command in ("run", "inspect", "example", "campbell"):
        assert command in proc.stdout
    for command in ("build", "reference", "import", "mesh-check", "export"):
        assert command in proc.stdout


def test_simulate_only_run_without_fe_stack(tmp_path: Path) -> None:
    """`flexbody run SCENE --no-rebuild` (and a scene without a spec) needs only the
    dynamics layer: it runs with dolfinx, gmsh and flexbody.preprocess unimportable."""
    from flexbody.core.model import write_model

    from .. import helpers

    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    scene = tmp_path / "spin.toml"
    scene.write_text(helpers.SPIN_SCENE)
    proc = _run(
        f"""
        from flexbody.cli import main
        code = main(["run", {str(scene)!r}, "-o", {str(tmp_path / "out")!r}, "--no-plots",
                     "--no-rebuild"])
        leaked = [m for m in sys.modules
                  if any(m == b or m.startswith(b + ".") for b in BLOCKED)]
        assert not leaked, leaked
        sys.exit(code)
        """
    )
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "results.h5").is_file()


def test_run_without_plots_imports_only_what_it_uses(tmp_path: Path) -> None:
    """A prescribed-motion `flexbody run --no-plots` loads neither scipy (0.07 s), nor
    matplotlib (0.27 s), nor numba (0.3-0.4 s): its start-up is what a short run costs
    (issue 32; docs/performance.md, "Start-up")."""
    from flexbody.core.model import write_model

    from .. import helpers

    write_model(tmp_path / "model.h5", helpers.one_mode_model())
    scene = tmp_path / "spin.toml"
    scene.write_text(helpers.SPIN_SCENE)
    proc = _run(
        f"""
        from flexbody.cli import main
        code = main(["run", {str(scene)!r}, "-o", {str(tmp_path / "out")!r}, "--no-plots",
                     "--no-rebuild"])
        heavy = sorted({{m.split(".")[0] for m in sys.modules}}
                       & {{"scipy", "matplotlib", "numba", "llvmlite"}})
        assert not heavy, heavy
        sys.exit(code)
        """
    )
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "results.csv").is_file()
