"""Cost curve of the preprocess: wall time per stage and peak memory against the DOF
count, on 1 and 2 MPI ranks, and the price of the whole preprocess over a modal
analysis alone (issue 16.2, 16.5).

For every size (the solid cantilever of ``benchmarks/preprocess_stages.py``, P2
hexahedra, 10 modes) and rank count, two fresh processes run (``mpirun -n R`` for
R > 1): the whole build (``preprocess.pipeline.build_model``) and the modal analysis
alone (mesh, K and M, eigen-solve: ``preprocess.pipeline.modal_analysis``).  Each
reports its stage times and its peak resident memory (``ru_maxrss``, summed over
ranks); the parent times each process.  Printed: a table per size and rank count,
the ratios whole / modal (process wall time, stage times, peak memory), the 2-rank
speed-up, and the exponent p of ``t ∝ N^p`` fitted (least squares in log-log) to
each stage; ``--plot`` draws the curve.

    nice .venv/bin/python benchmarks/preprocess_scaling.py [--sizes 10000 20000 40000]
        [--ranks 1 2] [--json out.json] [--plot docs/preprocess_scaling.png]
    .venv/bin/python benchmarks/preprocess_scaling.py --replot a.json b.json --plot P.png
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from benchmarks.preprocess_stages import spec_for_dofs  # noqa: E402

__all__ = ["fit_exponent", "main"]

N_MODES = 10
STAGES = (
    "mesh",
    "assemble K, M",
    "modes",
    "factorize K",
    "Krylov-Schur iterations",
    "static solves",
    "geometric stiffness",
    "invariants",
)


def fit_exponent(sizes, seconds) -> float:
    """p of ``seconds ≈ c · sizes^p`` by least squares on the logarithms."""
    x, y = np.log(np.asarray(sizes, float)), np.log(np.asarray(seconds, float))
    return float(np.polyfit(x, y, 1)[0])


def _peak_memory_bytes(comm) -> int:
    """Peak resident memory of this process summed over ranks [bytes]."""
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: kB
    return int(comm.allreduce(own))


def _worker(kind: str, dofs: int, out: Path) -> int:
    """One measured run in this (fresh) process; rank 0 writes the numbers to ``out``."""
    from mpi4py import MPI

    from preprocess import family, modal
    from preprocess.pipeline import build_model
    from preprocess.progress import StageTimer
    from preprocess.spec import ModesSpec, spec_from_dict

    spec = spec_from_dict(spec_for_dofs(dofs, N_MODES), REPO)
    start = time.perf_counter()
    if kind == "whole":
        report = build_model(spec, quiet=True)
        timings = {name.split(" (")[0]: t for name, t in report.timings.items()}
        timings.update(report.modes_details)
        n_dofs = report.n_dofs
    else:  # the modal analysis alone: the same stages up to the eigen-solve
        timer = StageTimer(quiet=True)
        with timer.stage("mesh"):
            body = family.mesh_of(spec)
        with timer.stage("assemble K, M"):
            disc = family.discretize(spec, body)
        with timer.stage("modes"):
            modal.compute_modes(disc, ModesSpec(count=N_MODES))
        timings = dict(timer.timings) | dict(disc.solver_timings)
        n_dofs = disc.n_dofs
    wall = time.perf_counter() - start
    peak = _peak_memory_bytes(MPI.COMM_WORLD)
    if MPI.COMM_WORLD.rank == 0:
        out.write_text(
            json.dumps({"dofs": n_dofs, "timings": timings, "wall": wall, "peak_bytes": peak})
        )
    return 0


def _mpi_environment() -> dict:
    env = dict(os.environ)
    env.update(
        OMPI_ALLOW_RUN_AS_ROOT="1",
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
        OMPI_MCA_rmaps_base_oversubscribe="1",
    )
    return env


def _measure(kind: str, dofs: int, ranks: int) -> dict:
    """Run one worker process (under mpirun for ranks > 1); its numbers plus the
    process's wall time as the parent saw it (start-up and imports included)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "numbers.json"
        cmd = [sys.executable, str(Path(__file__)), "--worker", kind, "--dofs", str(dofs)]
        cmd += ["--out", str(out)]
        if ranks > 1:
            cmd = [shutil.which("mpirun") or "mpirun", "-n", str(ranks), "--oversubscribe", *cmd]
        start = time.perf_counter()
        subprocess.run(cmd, check=True, env=_mpi_environment(), cwd=REPO)
        numbers = json.loads(out.read_text())
    numbers["process_wall"] = time.perf_counter() - start
    return numbers


def _stage_total(timings: dict) -> float:
    return sum(timings[s] for s in ("mesh", "assemble K, M", "modes") if s in timings) + sum(
        t
        for s, t in timings.items()
        if s in ("static solves", "geometric stiffness", "second-order points", "invariants")
    )


def _table(results: list[dict]) -> list[str]:
    lines = []
    header = f"{'DOFs':>8s} {'ranks':>5s} " + " ".join(f"{s[:12]:>12s}" for s in STAGES)
    lines.append(header + f" {'whole [s]':>9s} {'peak GB':>8s} {'/modal t':>8s} {'/modal m':>8s}")
    for r in results:
        w, m = r["whole"], r["modal"]
        cells = " ".join(f"{w['timings'].get(s, float('nan')):12.2f}" for s in STAGES)
        lines.append(
            f"{w['dofs']:8d} {r['ranks']:5d} {cells} {w['process_wall']:9.1f} "
            f"{w['peak_bytes'] / 1e9:8.2f} {w['process_wall'] / m['process_wall']:8.2f} "
            f"{w['peak_bytes'] / m['peak_bytes']:8.2f}"
        )
    return lines


def _plot(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(11, 4.2))
    for ranks, style in ((1, "-o"), (2, "--s")):
        rows = [r for r in results if r["ranks"] == ranks]
        if not rows:
            continue
        n = [r["whole"]["dofs"] for r in rows]
        ax_t.loglog(
            n, [r["whole"]["process_wall"] for r in rows], style, label=f"whole, {ranks} rank(s)"
        )
        if ranks == 1:
            for stage in (
                "factorize K",
                "Krylov-Schur iterations",
                "static solves",
                "geometric stiffness",
                "assemble K, M",
            ):
                ax_t.loglog(
                    n, [r["whole"]["timings"].get(stage, np.nan) for r in rows], ":.", label=stage
                )
        ax_m.loglog(
            n,
            [r["whole"]["peak_bytes"] / 1e9 for r in rows],
            style,
            label=f"whole, {ranks} rank(s)",
        )
        ax_m.loglog(
            n,
            [r["modal"]["peak_bytes"] / 1e9 for r in rows],
            style,
            alpha=0.4,
            label=f"modal analysis alone, {ranks} rank(s)",
        )
    ax_t.set_xlabel("DOFs")
    ax_t.set_ylabel("wall time [s]")
    ax_t.legend(fontsize=7)
    ax_t.grid(True, which="both", alpha=0.3)
    ax_m.set_xlabel("DOFs")
    ax_m.set_ylabel("peak memory, all ranks [GB]")
    ax_m.legend(fontsize=7)
    ax_m.grid(True, which="both", alpha=0.3)
    fig.suptitle("preprocess of the solid cantilever (P2 hex, 10 modes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2000, 14000, 41000])
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--json", type=Path, help="also write the numbers here")
    parser.add_argument("--plot", type=Path, help="draw the cost curve into this PNG")
    parser.add_argument(
        "--replot",
        type=Path,
        nargs="+",
        help="no measurement: draw --plot from the --json files of earlier runs",
    )
    parser.add_argument("--worker", choices=("whole", "modal"), help=argparse.SUPPRESS)
    parser.add_argument("--dofs", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return _worker(args.worker, args.dofs, args.out)
    if args.replot:
        results = [r for path in args.replot for r in json.loads(path.read_text())]
        results.sort(key=lambda r: (r["ranks"], r["whole"]["dofs"]))
        _plot(results, args.plot or Path("preprocess_scaling.png"))
        return 0
    if any(r > 1 for r in args.ranks) and shutil.which("mpirun") is None:
        parser.error("mpirun is not installed: give --ranks 1")

    _measure("whole", 2000, 1)  # warm the form JIT cache: compile time is not measured
    results = []
    for dofs in args.sizes:
        for ranks in args.ranks:
            # interleaved: the modal-only and whole runs of one size follow each other
            modal_run = _measure("modal", dofs, ranks)
            whole_run = _measure("whole", dofs, ranks)
            results.append({"ranks": ranks, "whole": whole_run, "modal": modal_run})
            print(
                f"  {whole_run['dofs']} DOFs, {ranks} rank(s): whole "
                f"{whole_run['process_wall']:.1f} s, modal alone {modal_run['process_wall']:.1f} s",
                flush=True,
            )
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores (shared, loaded)")
    for line in _table(results):
        print(line)
    one = [r for r in results if r["ranks"] == 1]
    if len(one) >= 2:
        n = [r["whole"]["dofs"] for r in one]
        fits = {
            stage: fit_exponent(n, [r["whole"]["timings"][stage] for r in one])
            for stage in STAGES
            if all(r["whole"]["timings"].get(stage, 0) > 0 for r in one)
        }
        fits["whole (process)"] = fit_exponent(n, [r["whole"]["process_wall"] for r in one])
        fits["peak memory"] = fit_exponent(n, [r["whole"]["peak_bytes"] for r in one])
        print(
            "fitted exponents p (t ∝ N^p, 1 rank): "
            + ", ".join(f"{k} {v:.2f}" for k, v in fits.items())
        )
    for dofs in sorted({r["whole"]["dofs"] for r in results}):
        by_ranks = {r["ranks"]: r for r in results if r["whole"]["dofs"] == dofs}
        if 1 in by_ranks and 2 in by_ranks:
            w1, w2 = by_ranks[1]["whole"], by_ranks[2]["whole"]
            print(
                f"{dofs} DOFs: 2-rank speed-up {w1['process_wall'] / w2['process_wall']:.2f} "
                f"(process), "
                f"{_stage_total(w1['timings']) / _stage_total(w2['timings']):.2f} (stages)"
            )
    for r in results:
        w, m = r["whole"], r["modal"]
        print(
            f"{w['dofs']} DOFs, {r['ranks']} rank(s): whole / modal alone = "
            f"{w['process_wall'] / m['process_wall']:.2f} (process), "
            f"{_stage_total(w['timings']) / _stage_total(m['timings']):.2f} (stages), "
            f"{w['peak_bytes'] / m['peak_bytes']:.2f} (peak memory)"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    if args.plot:
        _plot(results, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
