"""Parameter studies at the speed limit: ``flexbody sweep`` against its peers (issue 32).

The classic spin-up beam of ``benchmarks/dynamics_speed.py`` (8 modes, Eq. 1 about b3,
T = 15 s, dt = 15 s / 20 000).  Measured in one run, cases interleaved, min and median
of the repeats, with the 1-minute load average of each section:

1. ``sweep41``: a whole ``flexbody sweep`` process over 41 final rates (present theory,
   20 000 steps each; CPU time of the process, user + system, divided by 41) against
   Exudyn's ``ObjectFFRFreducedOrder`` run after run in one process (its own time per
   run: build + ``SolveDynamic``; the venv of ``dynamics_speed.py``);
2. ``map``: a 20 × 20 map (final rate × rise time, both theories, 26 667 steps a run)
   as one ``flexbody sweep`` process against separate ``flexbody run --no-plots``
   processes of its points (``--processes`` of the 400, sampled evenly over the grid,
   timed and scaled to 400), and the sampled runs' peaks against sweep.csv;
3. ``scaling``: ``run_sweep`` in-process against the number of points (ν = 8) and
   against ν = 2 … 64 (32 points), µs per run-step;
4. ``startup``: whole ``flexbody run --no-rebuild`` processes of the spin-up (present
   theory), with ``--no-plots`` and with its plots, against Exudyn's whole process of one
   run, wall and CPU, and a process that only imports numpy and h5py (the floor).

Writes ``<out-dir>/sweep-speed.json`` (default ``benchmarks/results/``).

    .venv/bin/python benchmarks/sweep_speed.py              # ~10 min on 2 shared cores
    .venv/bin/python benchmarks/sweep_speed.py --quick      # smoke run
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import dynamics_speed as ds  # noqa: E402

if "flexbody_beam_reference" not in sys.modules:  # dynamics_speed looks in tests/dynamics/
    import importlib.util

    _spec = importlib.util.spec_from_file_location(
        "flexbody_beam_reference", REPO / "tests" / "reference_models" / "beam_reference.py"
    )
    _module = importlib.util.module_from_spec(_spec)
    sys.modules["flexbody_beam_reference"] = _module
    _spec.loader.exec_module(_module)

from flexbody.core.model import write_model  # noqa: E402

SCENE = """\
[scene]
name = "spin_beam_sweep"
model = "spin_beam_{nu}.h5"
duration = {duration!r}
motion_stiffness = true
compare = {compare}

[motion]
type = "spin-up"
axis = [0.0, 0.0, 1.0]
final_rate = 4.0
rise_time = 15.0

[integrator]
dt = {dt!r}

[output]
second_order = false

[[output.points]]
name = "tip"
position = [10.0, 0.0, 0.0]
"""


def _stats(values) -> dict:
    return {"min": min(values), "median": statistics.median(values), "n": len(values)}


def _scene(folder: Path, nu: int, duration: float, compare: bool, name: str) -> Path:
    model = folder / f"spin_beam_{nu}.h5"
    if not model.exists():
        write_model(model, ds.spin_beam(nu, n_elements=max(20, nu)))
    path = folder / name
    dt = ds.RISE_TIME / ds.N_STEPS
    if nu > 16:  # within the resolution limit of the fastest mode (12 steps a period)
        from flexbody.core.model import read_model

        dt = min(dt, 2 * np.pi / float(read_model(model).omega.max()) / 12)
    path.write_text(SCENE.format(nu=nu, duration=duration, compare=str(compare).lower(), dt=dt))
    return path


def _process(argv: list[str]) -> tuple[float, float, subprocess.CompletedProcess]:
    """Wall and CPU (user + system of the child) of one process."""
    # as users meet it: byte-code caches written and read (a shell that sets
    # PYTHONDONTWRITEBYTECODE would charge every process the compile of every module)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=REPO)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode not in (0, 3):
        raise RuntimeError(f"{' '.join(argv)} failed: {proc.stderr[-800:]}")
    return wall, cpu, proc


def _exudyn(runs: int, folder: Path, venv: Path) -> dict | None:
    python, how = ds._exudyn_python(venv)
    if python is None:
        return None
    model = ds.spin_beam()
    n = model.nodes.shape[0]
    masses = np.full(n, ds.DENSITY * ds.AREA * ds.LENGTH / (n - 1))
    masses[[0, -1]] *= 0.5
    data = folder / "beam.npz"
    np.savez(
        data,
        nodes=model.nodes,
        phi=model.phi,
        omega=model.omega,
        masses=masses,
        rise_time=ds.RISE_TIME,
        final_rate=ds.FINAL_RATE,
    )
    worker = folder / "exudyn_worker.py"
    worker.write_text(ds._EXUDYN_WORKER)
    wall, cpu, proc = _process(
        [str(python), "-W", "ignore", str(worker), str(data), str(ds.N_STEPS), str(runs)]
    )
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    per_run = [b + i for b, i in zip(out["build_s"], out["integration_s"], strict=True)]
    return {"per_run_s": per_run, "process_wall_s": wall, "process_cpu_s": cpu, "venv": how}


def sweep41(repeats: int, exudyn_runs: int, folder: Path, venv: Path) -> dict:
    scene = _scene(folder, 8, ds.RISE_TIME, False, "sweep41.toml")
    argv = [sys.executable, "-m", "flexbody", "sweep", str(scene), "--no-plots"]
    argv += ["--vary", "motion.final_rate=0.25:10:41", "-o", str(folder / "sweep41")]
    cpu, wall, exu = [], [], []
    for _ in range(repeats):  # interleaved: a sweep process, then Exudyn's loop
        w, c, _ = _process(argv)
        wall.append(w)
        cpu.append(c)
        e = _exudyn(exudyn_runs, folder, venv)
        if e is not None:
            exu += e["per_run_s"]
    out = {
        "points": 41,
        "sweep_process_cpu_s": _stats(cpu),
        "sweep_process_wall_s": _stats(wall),
        "cpu_per_point_s": _stats([c / 41 for c in cpu]),
    }
    if exu:
        out["exudyn_per_run_s"] = _stats(exu)
        out["exudyn_over_sweep_point_min"] = min(exu) / (min(cpu) / 41)
        out["exudyn_over_sweep_point_median"] = statistics.median(exu) / (
            statistics.median(cpu) / 41
        )
    return out


def map20(repeats: int, processes: int, folder: Path) -> dict:
    duration = 20.0
    scene = _scene(folder, 8, duration, True, "map.toml")
    rates = np.linspace(0.5, 10.0, 20)
    rises = np.linspace(5.0, 20.0, 20)
    vary = [
        "--vary",
        "motion.final_rate=" + ",".join(repr(float(x)) for x in rates),
        "--vary",
        "motion.rise_time=" + ",".join(repr(float(x)) for x in rises),
    ]
    out_dir = folder / "map"
    argv = [sys.executable, "-m", "flexbody", "sweep", str(scene), "--no-plots", *vary]
    argv += ["-o", str(out_dir)]
    picks = np.linspace(0, 399, processes).round().astype(int)
    sweep_wall, run_wall, peaks_checked = [], [], []
    for r in range(repeats):
        w, _, _ = _process(argv)
        sweep_wall.append(w)
        for k in picks[r::repeats]:  # the sampled single runs, spread over the repeats
            i, j = divmod(int(k), 20)
            single = folder / f"single_{k}.toml"
            text = scene.read_text().replace("final_rate = 4.0", f"final_rate = {rates[i]!r}")
            single.write_text(text.replace("rise_time = 15.0", f"rise_time = {rises[j]!r}"))
            w, _, _ = _process(
                [
                    sys.executable,
                    "-m",
                    "flexbody",
                    "run",
                    str(single),
                    "--no-rebuild",
                    "--no-plots",
                    "-o",
                    str(folder / f"run_{k}"),
                ]
            )
            run_wall.append(w)
            peaks_checked.append(int(k))
    with open(out_dir / "sweep.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    worst = 0.0
    import h5py

    for k in peaks_checked:
        with h5py.File(folder / f"run_{k}" / "results.h5", "r") as f:
            for theory in ("present", "conventional"):
                u = f[f"{theory}/point_displacement"][()]
                peak = float(np.max(np.linalg.norm(u, axis=2)))
                row = rows[2 * k + (0 if theory == "present" else 1)]
                assert row["theory"] == theory
                worst = max(worst, abs(float(row["tip_peak"]) - peak) / max(peak, 1e-300))
    per_process = _stats(run_wall)
    return {
        "points": 400,
        "runs": 800,
        "steps_per_run": int(round(duration / (ds.RISE_TIME / ds.N_STEPS))),
        "sweep_process_wall_s": _stats(sweep_wall),
        "single_process_wall_s": per_process,
        "processes_timed": len(run_wall),
        "separate_400_estimate_s": {k: 400 * per_process[k] for k in ("min", "median")},
        "sweep_over_separate_min": min(sweep_wall) / (400 * per_process["min"]),
        "sweep_over_separate_median": statistics.median(sweep_wall) / (400 * per_process["median"]),
        "peaks_largest_relative_difference": worst,
    }


def startup(repeats: int, folder: Path, venv: Path) -> dict:
    """Whole ``flexbody run --no-rebuild`` processes of the spin-up (present theory,
    20 000 steps), with ``--no-plots`` and with its two PNGs, against Exudyn's whole
    process of one run of it (import, build, ``SolveDynamic``), interleaved: wall and CPU
    (user + system) of each process.  Also the floor no run can go below: a process that
    only imports numpy and h5py (the model file's reader)."""
    scene = _scene(folder, 8, ds.RISE_TIME, False, "startup.toml")
    base = [sys.executable, "-m", "flexbody", "run", str(scene), "--no-rebuild"]
    cases = {
        "run": base + ["--no-plots", "-o", str(folder / "startup_run")],
        "run_plots": base + ["-o", str(folder / "startup_plots")],
        "floor": [sys.executable, "-c", "import numpy, h5py"],
    }
    for argv in cases.values():  # byte-code caches and the page cache, once
        _process(argv)
    times: dict[str, tuple[list, list]] = {name: ([], []) for name in (*cases, "exudyn")}
    for _ in range(repeats):
        for name, argv in cases.items():
            w, c, _ = _process(argv)
            times[name][0].append(w)
            times[name][1].append(c)
        e = _exudyn(1, folder, venv)
        if e is not None:
            times["exudyn"][0].append(e["process_wall_s"])
            times["exudyn"][1].append(e["process_cpu_s"])
    out: dict = {}
    for name, (wall, cpu) in times.items():
        if wall:
            out[f"{name}_process_wall_s"] = _stats(wall)
            out[f"{name}_process_cpu_s"] = _stats(cpu)
    if times["exudyn"][0]:
        for name in cases:
            for kind, i in (("wall", 0), ("cpu", 1)):
                ours, theirs = times[name][i], times["exudyn"][i]
                out[f"{name}_over_exudyn_{kind}_min"] = min(ours) / min(theirs)
                out[f"{name}_over_exudyn_{kind}_median"] = statistics.median(
                    ours
                ) / statistics.median(theirs)
    return out


def scaling(folder: Path, quick: bool) -> dict:
    from flexbody.dynamics.sweep import plan_sweep, run_sweep

    rows = []
    cases = [(8, n) for n in ((4, 16) if quick else (4, 16, 64, 256))]
    cases += [(nu, 32) for nu in ((2, 16) if quick else (2, 4, 8, 16, 32, 64))]
    run_sweep(plan_sweep(_scene(folder, 2, 1.0, False, "warm.toml"), ["motion.final_rate=1,2"]))
    for nu, points in cases:
        duration = ds.RISE_TIME * (0.1 if nu > 16 else 1.0)
        scene = _scene(folder, nu, duration, False, f"scale_{nu}.toml")
        plan = plan_sweep(scene, [f"motion.final_rate=0.25:10:{points}"])
        start = time.perf_counter()
        result = run_sweep(plan)
        wall = time.perf_counter() - start
        rows.append(
            {
                "n_modes": nu,
                "points": points,
                "steps_per_run": plan.n_scene_steps // plan.n_runs,
                "wall_s": wall,
                "us_per_run_step": 1e6 * wall / plan.n_scene_steps,
                "batched_runs": result.info["batched_runs"],
                "estimate_s": plan.estimate_s,
            }
        )
        print(f"  ν={nu:3d} points={points:4d}: {rows[-1]['us_per_run_step']:.3f} µs/run-step")
    return {"rows": rows}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out-dir", type=Path, default=REPO / "benchmarks" / "results")
    parser.add_argument("--processes", type=int, default=12, help="single runs timed (map)")
    parser.add_argument(
        "--exudyn-venv", type=Path, default=Path(tempfile.gettempdir()) / "flexbody-exudyn-venv"
    )
    parser.add_argument(
        "--parts", nargs="+", choices=("sweep41", "map", "scaling", "startup"), default=None
    )
    args = parser.parse_args(argv)
    result: dict = {"cpu_count": os.cpu_count()}
    loads = {}
    with tempfile.TemporaryDirectory(prefix="flexbody-sweep-speed-") as tmp:
        folder = Path(tmp)
        for name, fun in (
            ("sweep41", lambda: sweep41(2 if args.quick else 3, 3, folder, args.exudyn_venv)),
            (
                "map",
                lambda: map20(1 if args.quick else 2, 4 if args.quick else args.processes, folder),
            ),
            ("scaling", lambda: scaling(folder, args.quick)),
            ("startup", lambda: startup(2 if args.quick else 3, folder, args.exudyn_venv)),
        ):
            if args.parts is not None and name not in args.parts:
                continue
            print(name, flush=True)
            before = os.getloadavg()[0]
            result[name] = fun()
            loads[name] = [before, os.getloadavg()[0]]
            print(json.dumps(result[name], indent=1), flush=True)
    result["load_average_1min"] = loads
    args.out_dir.mkdir(parents=True, exist_ok=True)
    path = args.out_dir / "sweep-speed.json"
    path.write_text(json.dumps(result, indent=2))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
