"""Issue 19 item 3 for builds: Ctrl-C during ``flexbody build`` is one line, exit 130.

gmsh's Python module sets SIGINT to SIG_DFL on import, which made Ctrl-C kill a
build with no message (exit −2); the preprocess commands hand the signal back to
Python.  A real build of the demo cantilever (≈10 s) interrupted right after it prints
its mesh size (so past gmsh's import and in assembly or the eigen-solve, however loaded
the machine); the earlier model file must survive unchanged.
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_bad_interrupted_build(tmp_path: Path) -> None:
    model = tmp_path / "cantilever.h5"
    model.write_bytes(b"earlier model")
    proc = subprocess.Popen(
        [sys.executable, "-m", "flexbody", "build", str(REPO / "meshes" / "cantilever.toml"),
         "-o", str(model)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    seen = []
    for line in proc.stderr:  # progress: "  mesh: 1280 elements, 39123 DOFs (…)"
        seen.append(line)
        if "DOFs (" in line:
            break
    assert proc.poll() is None, "".join(seen)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == (
        "flexbody: interrupted; no output was half-written and files from earlier runs are "
        "unchanged"
    )
    assert model.read_bytes() == b"earlier model"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cantilever.h5"]
