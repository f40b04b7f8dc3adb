"""Issue 19 item 3: Ctrl-C ends with one line and exit 130; stale temporaries go.

Real processes: a long run interrupted with SIGINT, and a temporary of a killed
writer (a process id that no longer exists) that the next write removes.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from flexbody.core.atomic import AtomicFileSet, remove_stale_temporaries, temporary_path
from flexbody.core.model import read_model, write_model

from .. import helpers

REPO = Path(__file__).resolve().parents[2]

LONG_SCENE = """
[scene]
name = "long"
model = "../models/one_mode.h5"
duration = 20000.0
[motion]
type = "constant"
angular_velocity = [0.0, 0.0, 0.5]
[integrator]
dt = 0.001
output_interval = 10.0
"""


def dead_pid() -> int:
    """The id of a process that has exited (and was reaped)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def wait_for_cpu_seconds(pid: int, seconds: float, timeout: float = 120.0) -> None:
    """Wait until process ``pid`` has used ``seconds`` of CPU time (user + system, from
    /proc): a point in its work that a loaded machine reaches later in wall time but not
    earlier in the program (a fixed sleep could land in the imports under load)."""
    ticks = os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        if (int(fields[11]) + int(fields[12])) / ticks >= seconds:  # utime, stime
            return
        time.sleep(0.05)
    raise AssertionError(f"process {pid} did not use {seconds} s of CPU in {timeout} s")


def test_bad_interrupt_exits_130_with_one_line(tmp_path: Path) -> None:
    helpers.write_models(tmp_path / "models")
    scene = helpers.write_scene(tmp_path / "scenes", LONG_SCENE)
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("earlier run\n")
    proc = subprocess.Popen(
        [sys.executable, "-m", "flexbody", "run", str(scene), "-o", str(out)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # 2e7 steps: far from done after 3 s of CPU, and well past the imports (about 1 s);
    # 2001 stored samples (every step stored would be refused as too large for memory)
    wait_for_cpu_seconds(proc.pid, 3.0)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert err.strip().splitlines() == [
        "flexbody: interrupted; no output was half-written and files from earlier "
        "runs are unchanged"
    ]
    assert (out / "results.csv").read_text() == "earlier run\n"
    assert sorted(p.name for p in out.iterdir()) == ["results.csv"]


def test_bad_stale_model_temporary_removed_and_reported(tmp_path: Path, capsys) -> None:
    model = helpers.one_mode_model()
    target = tmp_path / "model.h5"
    stale = tmp_path / f"model.h5.{dead_pid()}-0123abcd.tmp"
    stale.write_bytes(b"half a model")
    live = temporary_path(target)  # this process is alive: its temporary is not stale
    unrelated = tmp_path / "model.h5.notes.tmp"
    unrelated.write_text("not ours")
    write_model(target, model)
    err = capsys.readouterr().err
    assert not stale.exists()
    assert f"removed stale temporary {stale} (left by an interrupted run)" in err
    assert live.exists() and unrelated.exists()
    np.testing.assert_array_equal(read_model(target).omega, model.omega)


def test_bad_stale_results_temporary_removed(tmp_path: Path, capsys) -> None:
    stale = tmp_path / f"results.csv.{dead_pid()}-deadbeef.tmp"
    stale.write_text("t\n")
    with AtomicFileSet(tmp_path) as files:
        files.temporary("results.csv").write_text("t\n0\n")
    assert not stale.exists()
    assert (tmp_path / "results.csv").read_text() == "t\n0\n"
    assert "removed stale temporary" in capsys.readouterr().err


def test_bad_stale_legacy_temporary_only_when_old(tmp_path: Path) -> None:
    fresh = tmp_path / "model.h5.abcd1234.tmp"  # the old mkstemp pattern
    old = tmp_path / "model.h5.zz_y9x8w.tmp"
    for path in (fresh, old):
        path.write_text("x")
    past = time.time() - 3600
    os.utime(old, (past, past))
    removed = remove_stale_temporaries(tmp_path / "model.h5", quiet=True)
    assert removed == [old]
    assert fresh.exists()


def test_bad_stale_temporary_of_a_name_with_glob_characters(tmp_path: Path) -> None:
    # a model named with glob metacharacters: only its own leftovers match
    stale = tmp_path / f"run[1]*.h5.{dead_pid()}-deadbeef.tmp"
    other = tmp_path / f"run1x.h5.{dead_pid()}-deadbeef.tmp"  # would match an unescaped glob
    for path in (stale, other):
        path.write_text("x")
    removed = remove_stale_temporaries(tmp_path / "run[1]*.h5", quiet=True)
    assert removed == [stale]
    assert other.exists()
