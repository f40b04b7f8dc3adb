"""Which step loop should a run use? The C loop, numba and numpy compared (issue 32).

The prescribed-motion generalized-α loop exists three times
(:mod:`flexbody.dynamics.step_kernel`): in C (the extension
``flexbody.dynamics._compiled_loops``, built by ``pip install``), compiled by numba, and
as the numpy loop of :func:`flexbody.dynamics.integrators.generalized_alpha`.  What a
process pays for each is its per-step cost and its once-per-process start-up.  Measured
here, in one process and interleaved (the order rotates from repeat to repeat), min and
median of repeats:

1. the whole ``generalized_alpha(..., kernel=K)`` call (coefficient tables, the loop,
   the kept states) for K = ``c``, ``numpy`` and warm ``numba``, on the classic spin-up
   beam (``benchmarks/dynamics_speed.py`` :func:`spin_beam`: L = 10 m, both bending
   planes, spun up about b3 to 4 rad/s in 15 s, steps of 15 s / 20 000) with ν = 2, 8, 32
   modes and the first 100, 1 000 and 20 000 steps; µs a step;
2. the loop alone (the kernel called on prepared tables), C against warm numba;
3. start-up, each in fresh interpreters: ``import flexbody.dynamics._compiled_loops``
   after ``import flexbody.dynamics``; ``import numba`` and the first call of the cached
   numba kernel; and the wall time of ``python -c`` with each import against
   ``python -c pass``;

and from them the break-even step counts (numba's start-up over what it saves a step).
Writes ``<out-dir>/compiled-break-even.json`` (default ``benchmarks/results/``).

    .venv/bin/python benchmarks/compiled_break_even.py            # ~1-2 min
    .venv/bin/python benchmarks/compiled_break_even.py --quick    # smoke run
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
for path in (REPO, HERE):
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

from common import RESULTS, machine_line, write_json  # noqa: E402
from dynamics_speed import FINAL_RATE, N_STEPS, RISE_TIME, spin_beam  # noqa: E402

from flexbody.dynamics import equations as eqs  # noqa: E402
from flexbody.dynamics import integrators, step_kernel  # noqa: E402
from flexbody.dynamics.kinematics import frame_history  # noqa: E402
from flexbody.dynamics.motion import SpinUp  # noqa: E402

#: Mode counts and step counts measured.
MODES = (2, 8, 32)
STEPS = (100, 1_000, 20_000)
#: The step of the 20 000-step, 15 s spin-up [s].
DT = RISE_TIME / N_STEPS
RHO_INF = 0.9


def _stats(values: list[float]) -> dict:
    return {"min": min(values), "median": statistics.median(values), "n": len(values)}


def _system(nu: int):
    """``system_terms`` of the spin-up beam with ν modes (present theory, 1 % damping)."""
    model = spin_beam(nu)
    terms = eqs.body_terms(model, motion_stiffness=True, damping_ratio=0.01)
    motion = SpinUp(axis=[0.0, 0.0, 1.0], final_rate=FINAL_RATE, rise_time=RISE_TIME)

    def system_terms(t):
        return eqs.prescribed_modal_system_terms(terms, frame_history(motion, t))

    return system_terms, model.n_modes


def _loops() -> list[str]:
    """The loops this machine has, of ``c``, ``numba``, ``numpy``."""
    have = []
    if step_kernel.c_steps() is not None:
        have.append("c")
    if step_kernel.numba_steps() is not None:
        have.append("numba")
    return have + ["numpy"]


def integration(repeats: int, steps: tuple[int, ...]) -> dict:
    """µs a step of the whole ``generalized_alpha`` call for each loop, ν and step count."""
    loops = _loops()
    if "numba" in loops:  # numba's start-up paid before anything is timed
        system_terms, nu = _system(2)
        integrators.generalized_alpha(
            system_terms, np.arange(3) * DT, np.zeros(nu), np.zeros(nu), kernel="numba"
        )
    rows = []
    for nu in MODES:
        system_terms, n_modes = _system(nu)
        q0 = np.zeros(n_modes)
        for n in steps:
            times = np.arange(n + 1) * DT
            samples: dict[str, list[float]] = {k: [] for k in loops}
            answers = {}
            for rep in range(repeats):
                order = loops[rep % len(loops) :] + loops[: rep % len(loops)]
                for kernel in order:
                    report: dict = {}
                    start = time.perf_counter()
                    q, _, _ = integrators.generalized_alpha(
                        system_terms, times, q0, q0, RHO_INF, kernel=kernel, report=report
                    )
                    samples[kernel].append(time.perf_counter() - start)
                    assert report["kernel"] == kernel, report
                    answers[kernel] = q
            peak = float(np.abs(answers["numpy"]).max())
            row = {"nu": n_modes, "n_steps": n}
            for kernel in loops:
                stats = _stats(samples[kernel])
                row[kernel] = {
                    "us_per_step_min": stats["min"] / n * 1e6,
                    "us_per_step_median": stats["median"] / n * 1e6,
                    "s_min": stats["min"],
                    "n": stats["n"],
                    "max_diff_vs_numpy_of_peak": float(
                        np.abs(answers[kernel] - answers["numpy"]).max() / max(peak, 1e-300)
                    ),
                }
            rows.append(row)
            print(
                f"  nu={n_modes:3d} steps={n:6d}  "
                + "  ".join(f"{k} {row[k]['us_per_step_min']:8.3f}" for k in loops)
                + "  µs/step (min)",
                flush=True,
            )
    return {"loops": loops, "rows": rows}


def loop_only(repeats: int, steps: tuple[int, ...]) -> dict:
    """µs a step of the kernel call alone (prepared tables), C against warm numba."""
    kernels = {"c": step_kernel.c_steps(), "numba": step_kernel.numba_steps()}
    kernels = {k: f for k, f in kernels.items() if f is not None}
    if not kernels:
        return {"skipped": "neither the C module nor numba is available"}
    par = integrators.generalized_alpha_parameters(RHO_INF)
    params = np.array([par.alpha_m, par.alpha_f, par.gamma, par.beta])
    rows = []
    n = max(steps)
    for nu in MODES:
        system_terms, n_modes = _system(nu)
        times = np.arange(n + 1) * DT
        h = np.diff(times)
        s = system_terms(times[1:] - par.alpha_f * h)
        arrays = [
            np.ascontiguousarray(a, dtype=float)
            for a in (s.g_const, s.g_coef, s.g_basis, s.k_const, s.k_coef, s.k_basis, s.r, h)
        ]
        slot = np.arange(n, dtype=np.int64)
        out = np.empty((n, 3 * n_modes))
        samples: dict[str, list[float]] = {k: [] for k in kernels}
        names = list(kernels)
        for rep in range(repeats + 1):  # the first round warms up, untimed
            for name in names[rep % len(names) :] + names[: rep % len(names)]:
                x = np.zeros(3 * n_modes)
                start = time.perf_counter()
                failed = kernels[name](*arrays, params, x, slot, out)
                elapsed = time.perf_counter() - start
                assert failed == -1
                if rep:
                    samples[name].append(elapsed)
        row = {"nu": n_modes, "n_steps": n}
        for name in names:
            stats = _stats(samples[name])
            row[name] = {
                "us_per_step_min": stats["min"] / n * 1e6,
                "us_per_step_median": stats["median"] / n * 1e6,
            }
        rows.append(row)
        print(
            f"  loop alone nu={n_modes:3d}: "
            + "  ".join(f"{k} {row[k]['us_per_step_min']:.3f}" for k in names)
            + " µs/step (min)",
            flush=True,
        )
    return {"rows": rows}


_IMPORT_C = """
import json, time, importlib
import flexbody.dynamics
t0 = time.perf_counter()
importlib.import_module("flexbody.dynamics._compiled_loops")
print(json.dumps({"import_s": time.perf_counter() - t0}))
"""

_START_NUMBA = """
import json, time
import numpy as np
import flexbody.dynamics
from flexbody.dynamics import step_kernel
t0 = time.perf_counter()
import numba
t1 = time.perf_counter()
kernel = step_kernel.numba_steps()
nu = 2
kernel(np.zeros((nu, nu)), np.zeros((1, 1)), np.zeros((1, nu, nu)), np.eye(nu),
       np.zeros((1, 1)), np.zeros((1, nu, nu)), np.zeros((1, nu)), np.ones(1),
       np.array([0.4, 0.47, 0.57, 0.28]), np.zeros(3 * nu),
       np.full(1, -1, dtype=np.int64), np.zeros((1, 3 * nu)))
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1, "total_s": t2 - t0}))
"""


def _fresh(code: str, env: dict) -> dict:
    import json

    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _wall(args: list[str], env: dict) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def startup(repeats: int) -> dict:
    """Start-up costs, each in fresh interpreters."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop(step_kernel.DISABLE_ENV, None)
    env.pop(step_kernel.DISABLE_COMPILED_ENV, None)
    loops = _loops()
    result: dict = {}
    if "c" in loops:
        runs = [_fresh(_IMPORT_C, env) for _ in range(repeats)]
        result["c_import_s"] = _stats([r["import_s"] for r in runs])
    else:
        result["c_import_s"] = {"skipped": "the C module is not built"}
    if "numba" in loops:
        runs = [_fresh(_START_NUMBA, env) for _ in range(repeats)]
        for key in ("import_s", "first_call_s", "total_s"):
            result[f"numba_{key}"] = _stats([r[key] for r in runs])
    else:
        result["numba_total_s"] = {"skipped": "numba not installed"}
    commands = {
        "pass": ["-c", "pass"],
        "import flexbody.dynamics": ["-c", "import flexbody.dynamics"],
        "import flexbody.dynamics._compiled_loops": [
            "-c",
            "import flexbody.dynamics._compiled_loops",
        ],
        "import numba": ["-c", "import numba"],
    }
    if "c" not in loops:
        commands.pop("import flexbody.dynamics._compiled_loops")
    if "numba" not in loops:
        commands.pop("import numba")
    walls: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(repeats):  # interleaved
        for name, args in commands.items():
            walls[name].append(_wall(args, env))
    result["python_c_wall_s"] = {name: _stats(v) for name, v in walls.items()}
    for key, value in result.items():
        if isinstance(value, dict) and "min" in value:
            print(f"  {key}: {value['min'] * 1e3:.2f} ms (min), {value['median'] * 1e3:.2f} ms")
    for name, value in result["python_c_wall_s"].items():
        print(f"  python -c '{name}': {value['min'] * 1e3:.1f} ms (min)")
    return result


def break_even(rows: list[dict], numba_start_s: float | None) -> list[dict]:
    """Steps from which warm-up-included numba beats numpy, and beats C (never)."""
    out = []
    for row in rows:
        entry = {"nu": row["nu"], "n_steps": row["n_steps"]}
        if numba_start_s is not None and "numba" in row:
            saved = row["numpy"]["us_per_step_min"] - row["numba"]["us_per_step_min"]
            entry["numba_vs_numpy_break_even_steps"] = (
                numba_start_s / (saved * 1e-6) if saved > 0 else float("inf")
            )
        if "c" in row:
            entry["numpy_over_c"] = row["numpy"]["us_per_step_min"] / row["c"]["us_per_step_min"]
            if "numba" in row:
                entry["numba_over_c"] = (
                    row["numba"]["us_per_step_min"] / row["c"]["us_per_step_min"]
                )
        out.append(entry)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=RESULTS)
    parser.add_argument("--quick", action="store_true", help="few repeats, short runs")
    args = parser.parse_args(argv)
    repeats = 2 if args.quick else 7
    steps = (100, 1_000) if args.quick else STEPS
    began = time.perf_counter()
    print(f"compiled break-even: {machine_line()}, loops {_loops()}", flush=True)
    print("1. generalized_alpha, whole call", flush=True)
    whole = integration(repeats, steps)
    print("2. the loop alone", flush=True)
    alone = loop_only(repeats, steps)
    print("3. start-up (fresh interpreters)", flush=True)
    start = startup(3 if args.quick else 7)
    numba_total = start.get("numba_total_s", {}).get("min")
    data = {
        "machine": machine_line(),
        "load_average": list(os.getloadavg()),
        "dt_s": DT,
        "rho_inf": RHO_INF,
        "repeats": repeats,
        "generalized_alpha": whole,
        "loop_only": alone,
        "startup": start,
        "break_even": break_even(whole["rows"], numba_total),
        "wall_s": time.perf_counter() - began,
    }
    path = write_json(args.out_dir / "compiled-break-even.json", data)
    print(f"wrote {path} ({data['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
