"""Check flexbody as a plain ``pip install`` gives it: every command works or refuses in one line.

    python3 scripts/check_pip_install.py [--keep VENV] [--extras structural]

Makes a fresh venv WITHOUT Debian's packages (``python3 -m venv``, no system site
packages), installs this checkout into it with pip (numpy, scipy, h5py and matplotlib
from PyPI; gmsh too with ``--extras structural``), and runs every ``flexbody`` subcommand
from an empty folder on the shipped specs, scenes and CAD part.  Each must either succeed
(exit 0) or refuse with exit 2 and exactly one ``flexbody: error:`` line that names what
to install (``pip install``, ``make setup`` or ``apt-get``) or what to do instead
(``--no-rebuild``, or ``flexbody build`` for a model that is not there), and never a
traceback.  Needs the package index (it downloads the
wheels), so it is not part of the test suite; docs/architecture.md says when to run it.
Prints one line per command and exits 1 if any command breaks the rule.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: Words a refusal must contain one of: how to get what the command needs (a module to
#: install, or for a missing model the command that builds it).
_ADVICE = ("pip install", "make setup", "apt-get", "--no-rebuild", "flexbody build")


def _commands(work: Path) -> list[tuple[str, list[str]]]:
    meshes, scenes = REPO / "meshes", REPO / "scenes"
    model = str(work / "synthetic.h5")
    spin = ["--spin-axis", "0", "0", "1", "--max-speed", "3"]
    decks = REPO.parent / "shared" / "nastran" / "beam_cantilever_cbar_cbeam"
    op2 = decks / "beam_modes_m1.op2"
    return [
        ("help", ["--help"]),
        ("example", ["example", "simple", "-o", str(work / "ex")]),
        ("build beam spec", ["build", str(meshes / "spin_beam_krb.toml"), "-o", "b.h5"]),
        ("build solid spec", ["build", str(meshes / "cantilever.toml"), "-o", "c.h5"]),
        ("build mixed spec", ["build", str(meshes / "bracket_boom.toml"), "-o", "m.h5"]),
        ("inspect CAD", ["inspect", str(meshes / "plate_with_hole.step")]),
        ("inspect model", ["inspect", model]),
        ("run, model to build", ["run", str(scenes / "fig7_plate_spinup.toml"), "-o", "r1"]),
        ("run a shipped scene by name", ["run", "spin_beam_krb_4", "--no-plots", "-o", "r3"]),
        ("run --animate", ["run", str(scenes / "fig7_plate_spinup.toml"), "--animate", "-o", "r4"]),
        ("run several bodies by name", ["run", "two_booms", "--no-plots", "-o", "r5"]),
        ("run auto, solid", ["run", str(scenes / "cantilever_spinup_auto.toml"), "-o", "r2"]),
        ("reference", ["reference", str(scenes / "cantilever_spinup.toml"), "-o", "ref"]),
        ("mesh-check", ["mesh-check", str(meshes / "plate_with_hole.toml")]),
        ("mesh-convergence", ["mesh-convergence", str(meshes / "cantilever.toml")]),
        ("campbell", ["campbell", model, *spin, "-o", "cb"]),
        ("export", ["export", model, "--to", "mbdyn", "-o", "s.fem"]),
        ("compare-modes", ["compare-modes", str(decks / "beam_modes.dat"), str(op2), "-o", "cm"]),
        ("build a deck", ["build", str(decks / "beam_modes.dat"), "-o", "d.h5"]),
        (
            "sweep",
            ["sweep", str(scenes / "fig7_plate_spinup.toml")]
            + ["--vary", "motion.final_rate=1:2:3", "-o", "sw"],
        ),
    ]


def _synthetic_model(python: Path, path: Path) -> None:
    """A small model written by the installed package itself (no mesher needed)."""
    code = (
        "import numpy as np\n"
        "from flexbody.core.model import FlexibleBodyModel, write_model\n"
        "n, nu = 3, 2\n"
        "phi = np.zeros((n, 3, nu)); phi[:, 1, 0] = [0, 0.5, 1]; phi[:, 2, 1] = [0, 0.5, 1]\n"
        "e = np.zeros((nu, nu, 3, 3)); e[0, 0, 1, 1] = e[1, 1, 2, 2] = 1\n"
        "m = FlexibleBodyModel.from_arrays(omega=[1.0, 2.0], mass=3.0,\n"
        "    first_moment=[1.5, 0, 0], inertia=np.diag([0.1, 1.5, 1.5]),\n"
        "    modal_momentum=[[0, 1, 0], [0, 0, 1]], modal_first_moment=np.zeros((nu, 3, 3)),\n"
        "    modal_second_moment=e,\n"
        "    motion_stiffness=np.zeros((21, nu, nu)),\n"
        "    nodes=[[0, 0, 0], [0.5, 0, 0], [1, 0, 0]], phi=phi)\n"
        f"write_model({str(path)!r}, m)\n"
    )
    subprocess.run([str(python), "-c", code], check=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--keep", type=Path, help="make (or reuse) the venv here and keep it")
    parser.add_argument("--extras", default="", help="extras to install, e.g. structural")
    args = parser.parse_args(argv)
    scratch = Path(tempfile.mkdtemp(prefix="flexbody-pip-"))
    venv = args.keep or scratch / "venv"
    try:
        if not (venv / "bin" / "python").exists():
            subprocess.run(["/usr/bin/python3", "-m", "venv", str(venv)], check=True)
        target = f"{REPO}[{args.extras}]" if args.extras else str(REPO)
        subprocess.run([str(venv / "bin" / "pip"), "install", "-q", target], check=True)
        work = scratch / "work"
        work.mkdir()
        _synthetic_model(venv / "bin" / "python", work / "synthetic.h5")
        # the wheel carries the C step loops (setup.py) where pip found a C compiler
        proc = subprocess.run(
            [str(venv / "bin" / "python"), "-c", "import flexbody.dynamics._compiled_loops"],
            cwd=work,
            capture_output=True,
            text=True,
        )
        failures = int(proc.returncode != 0)
        print(f"{'ok  ' if proc.returncode == 0 else 'FAIL'} C step loops built by pip")
        for name, argv_ in _commands(work):
            proc = subprocess.run(
                [str(venv / "bin" / "flexbody"), *argv_],
                cwd=work,
                capture_output=True,
                text=True,
                timeout=600,
            )
            errors = [line for line in proc.stderr.splitlines() if "error:" in line]
            ok = proc.returncode == 0 or (
                proc.returncode == 2
                and len(errors) == 1
                and "Traceback" not in proc.stderr
                and any(word in errors[0] for word in _ADVICE)
            )
            failures += not ok
            shown = errors[0] if errors else f"exit {proc.returncode}"
            print(f"{'ok  ' if ok else 'FAIL'} {name}: {shown[:160]}")
            if not ok:
                print(proc.stderr[-2000:], file=sys.stderr)
        return 1 if failures else 0
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
