"""How fast is the reduced model? Dynamics cost, measured as ratios in one run (issue 17).

The scene is the classic spin-up beam (issue 14): L = 10 m, E = 7e10 Pa,
ρ = 3000 kg/m³, A = 4e-4 m², I = 2e-7 m⁴ (both bending planes), clamped at O,
spun up about b3 by Eq. 1 to Ω = 4 rad/s in T = 15 s (ω₁ = 3.80 rad/s), 8 modes
(4 per plane, a 20-element Hermite beam: ``tests/reference_models/beam_reference.py``),
20 000 generalized-α steps over 15 s.  Measured, interleaved, min and median of
repeats:

1. integration of the scene, fast path vs the step-by-step reference path
   (``simulate_prescribed(path=...)``), both theories;
2. a whole ``flexbody run --no-rebuild`` of the scene (both theories, plots; and
   ``--no-plots``) and its split: start-up (imports), integration, outputs
   (hub loads, energy), results files, plots;
3. per-step cost against ν = 2 … 64 and against the step count, for both
   loops of :func:`flexbody.dynamics.integrators.generalized_alpha_affine` (affine
   maps / per-step solve), against the time of one ν × ν LU solve;
4. scipy ``solve_ivp`` RK45 and DOP853 on the project's own right-hand side;
5. free motion (spinning free beam with a hub, 6 + ν unknown speeds):
   fast vs reference implicit midpoint;
6. Exudyn's C++ ``ObjectFFRFreducedOrder`` (no motion stiffness) on the same
   scene: ``pip install exudyn`` into a venv of its own under the temp folder
   (``--exudyn-venv``); skipped with the reason if it does not install.

Writes ``<out-dir>/dynamics-speed.json`` (default ``benchmarks/results/``) and prints a
summary.

    .venv/bin/python benchmarks/dynamics_speed.py            # ~3-5 min on 2 cores
    .venv/bin/python benchmarks/dynamics_speed.py --quick    # smoke run
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from flexbody.core.model import write_model  # noqa: E402
from flexbody.dynamics import integrators, step_kernel  # noqa: E402
from flexbody.dynamics.motion import SpinUp  # noqa: E402
from flexbody.dynamics.simulate import simulate_free, simulate_prescribed  # noqa: E402

#: The spin-up beam of issue 14 (SI).
LENGTH, YOUNG, DENSITY, AREA, SECOND_MOMENT = 10.0, 7e10, 3000.0, 4e-4, 2e-7
RISE_TIME, FINAL_RATE, N_STEPS = 15.0, 4.0, 20_000


def _beam_reference():
    key = "flexbody_beam_reference"
    if key not in sys.modules:
        path = REPO / "tests" / "reference_models" / "beam_reference.py"
        spec = importlib.util.spec_from_file_location(key, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        spec.loader.exec_module(module)
    return sys.modules[key]


def spin_beam(n_modes: int = 8, n_elements: int = 20):
    """The spin-up beam as a model with ``n_modes`` (half per bending plane)."""
    ei = YOUNG * SECOND_MOMENT
    fe = _beam_reference().cantilever(
        n_elements=max(n_elements, n_modes),
        n_modes_per_plane=max(1, n_modes // 2),
        length=LENGTH,
        rho_area=DENSITY * AREA,
        ei_chord=ei,
        ei_flap=ei,
    )
    return fe.model


def _motion() -> SpinUp:
    return SpinUp(axis=[0.0, 0.0, 1.0], final_rate=FINAL_RATE, rise_time=RISE_TIME)


def _stats(values: list[float]) -> dict:
    return {"min": min(values), "median": statistics.median(values), "n": len(values)}


def _timed(fun) -> tuple[float, object]:
    start = time.perf_counter()
    out = fun()
    return time.perf_counter() - start, out


# ------------------------------------------------------------- 1. integration
#: The fast path's step loops measured: the numba kernel (when numba imports) and numpy
#: (the C loop against both: benchmarks/compiled_break_even.py).
FAST_KERNELS = ("numba", "numpy")


def _kernels() -> tuple[str, ...]:
    return FAST_KERNELS if step_kernel.numba_steps() is not None else ("numpy",)


def _warm_numba() -> None:
    """Pay numba's once-per-process start-up before anything is timed."""
    if "numba" in _kernels():
        simulate_prescribed(spin_beam(2), _motion(), 0.01, dt=0.001, kernel="numba")


def numba_startup(repeats: int) -> dict:
    """numba's once-per-process cost: its import and the first (cached) kernel call."""
    if "numba" not in _kernels():
        return {"skipped": "numba not installed"}
    code = textwrap.dedent(
        """
        import json, time
        import numpy as np
        from flexbody.dynamics import step_kernel
        t0 = time.perf_counter()
        kernel = step_kernel.numba_steps()
        t1 = time.perf_counter()
        nu = 2
        kernel(np.zeros((nu, nu)), np.zeros((1, 1)), np.zeros((1, nu, nu)), np.eye(nu),
               np.zeros((1, 1)), np.zeros((1, nu, nu)), np.zeros((1, nu)), np.ones(1),
               np.array([0.4, 0.47, 0.57, 0.28]), np.zeros(3 * nu),
               np.full(1, -1, dtype=np.int64), np.zeros((1, 3 * nu)))
        t2 = time.perf_counter()
        print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1}))
        """
    )
    env = dict(os.environ, PYTHONPATH=str(REPO))
    runs = []
    for _ in range(repeats):
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
        )
        runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    total = [r["import_s"] + r["first_call_s"] for r in runs]
    return {
        "import_s": _stats([r["import_s"] for r in runs]),
        "first_call_s": _stats([r["first_call_s"] for r in runs]),
        "total_s": _stats(total),
    }


def integration(repeats: int, ref_repeats: int, n_steps: int) -> dict:
    model = spin_beam()
    dt = RISE_TIME / n_steps
    runs: dict[str, list[float]] = {}
    totals: dict[str, list[float]] = {}
    peaks = {}
    kernels = _kernels()
    _warm_numba()
    for r in range(repeats):
        cases = [(f"fast-{kernel}", kernel, stiff) for kernel in kernels for stiff in (True, False)]
        if r < ref_repeats:
            cases += [("reference", "auto", True), ("reference", "auto", False)]
        for name, kernel, stiff in cases:
            path = "reference" if name == "reference" else "fast"
            res = simulate_prescribed(
                model,
                _motion(),
                RISE_TIME,
                dt=dt,
                motion_stiffness=stiff,
                path=path,
                kernel=kernel,
            )
            if path == "fast":
                assert res.info["kernel"] == kernel, res.info
            key = f"{name}/{'present' if stiff else 'conventional'}"
            runs.setdefault(key, []).append(res.info["integration_s"])
            totals.setdefault(key, []).append(res.info["wall_time_s"])
            tip = res.q @ model.phi[-1].T
            peaks[key] = float(np.max(np.abs(tip)))
    for key, peak in peaks.items():  # a speed-up of a wrong answer is no speed-up
        ref_peak = peaks[f"reference/{key.split('/')[1]}"]
        if abs(peak - ref_peak) > 1e-8 * abs(ref_peak):
            raise AssertionError(
                f"{key}: tip peak {peak!r} differs from the reference's {ref_peak!r}"
            )
    out = {
        k: {"integration_s": _stats(v), "with_outputs_s": _stats(totals[k])}
        for k, v in runs.items()
    }
    for theory in ("present", "conventional"):
        ref = out[f"reference/{theory}"]["integration_s"]
        for kernel in kernels:
            fast = out[f"fast-{kernel}/{theory}"]["integration_s"]
            out[f"speedup_{theory}_{kernel}"] = {
                "min_over_min": ref["min"] / fast["min"],
                "median_over_median": ref["median"] / fast["median"],
            }
    out["tip_peak_m"] = peaks
    out["n_steps"] = n_steps
    out["n_modes"] = model.n_modes
    out["kernels"] = list(kernels)
    return out


# ------------------------------------------------------------- 2. whole run
_SCENE = """\
[scene]
name = "spin_beam_speed"
model = "spin_beam.h5"
duration = {duration}
motion_stiffness = true
compare = true

[motion]
type = "spin-up"
axis = [0.0, 0.0, 1.0]
final_rate = {rate}
rise_time = {rise}

[integrator]
method = "generalized-alpha"
dt = {dt}
rho_inf = 0.9

[output]
second_order = false  # the synthetic beam model carries no second-order point matrices

[[output.points]]
name = "tip"
position = [{length}, 0.0, 0.0]
"""


def _write_scene(folder: Path, n_steps: int) -> Path:
    """The scene file: n_steps of the benchmark's step RISE_TIME / N_STEPS (quick: fewer)."""
    write_model(folder / "spin_beam.h5", spin_beam())
    scene = folder / "spin_beam.toml"
    dt = RISE_TIME / N_STEPS  # within the step limit of the 8th mode; --quick runs shorter
    scene.write_text(
        _SCENE.format(
            duration=dt * n_steps,
            rate=FINAL_RATE,
            rise=RISE_TIME,
            dt=dt,
            length=LENGTH,
        )
    )
    return scene


def whole_run(repeats: int, n_steps: int) -> dict:
    python = sys.executable
    env = dict(os.environ, PYTHONPATH=str(REPO))
    times: dict[str, list[float]] = {"run_with_plots_s": [], "run_no_plots_s": [], "imports_s": []}
    with tempfile.TemporaryDirectory(prefix="flexbody-speed-") as tmp:
        folder = Path(tmp)
        scene = _write_scene(folder, n_steps)
        for _ in range(repeats):
            for key, extra in (("run_with_plots_s", []), ("run_no_plots_s", ["--no-plots"])):
                cmd = [
                    python,
                    "-m",
                    "flexbody",
                    "run",
                    str(scene),
                    "-o",
                    str(folder / "out"),
                    "--no-rebuild",
                ]
                elapsed, proc = _timed(
                    lambda cmd=cmd, extra=extra: subprocess.run(
                        cmd + extra, capture_output=True, text=True, env=env, cwd=REPO
                    )
                )
                if proc.returncode != 0:
                    raise RuntimeError(f"dynamics run failed: {proc.stderr}")
                times[key].append(elapsed)
            code = (
                "import flexbody.dynamics.cli, flexbody.dynamics.results, "
                "flexbody.dynamics.scene, flexbody.dynamics.report"
            )
            elapsed, _ = _timed(
                lambda code=code: subprocess.run([python, "-c", code], env=env, check=True)
            )
            times["imports_s"].append(elapsed)
        split = _split_in_process(scene, repeats, folder)
    return {key: _stats(v) for key, v in times.items()} | {"split": split}


def _split_in_process(scene_path: Path, repeats: int, folder: Path) -> dict:
    parts: dict[str, list[float]] = {}
    # what a fresh `flexbody run` does: numba is not warm there, and for this scene the
    # work is below COMPILED_MIN_WORK, so kernel="auto" runs numpy; the benchmark's own
    # process has warmed numba, which would otherwise make "auto" pick it here
    saved = os.environ.get(step_kernel.DISABLE_ENV)
    os.environ[step_kernel.DISABLE_ENV] = "1"
    try:
        return _split_runs(scene_path, repeats, folder, parts)
    finally:
        if saved is None:
            del os.environ[step_kernel.DISABLE_ENV]
        else:
            os.environ[step_kernel.DISABLE_ENV] = saved


def _split_runs(scene_path: Path, repeats: int, folder: Path, parts: dict) -> dict:
    from flexbody.dynamics.plotting import write_plots
    from flexbody.dynamics.results import run_scene, write_results
    from flexbody.dynamics.scene import load_scene

    for _ in range(repeats):
        t_load, scene = _timed(lambda: load_scene(scene_path))
        t_run, run = _timed(lambda scene=scene: run_scene(scene))
        integ = sum(r.result.info["integration_s"] for r in run.runs.values())
        outs = sum(r.result.info["outputs_s"] for r in run.runs.values())
        t_files, _ = _timed(lambda run=run: write_results(folder / "split", run))
        t_plots, _ = _timed(lambda run=run: write_plots(folder / "split", run))
        for key, val in (
            ("load_scene_s", t_load),
            ("integration_s", integ),
            ("outputs_s", outs),
            ("run_scene_other_s", t_run - integ - outs),
            ("results_files_s", t_files),
            ("plots_s", t_plots),
        ):
            parts.setdefault(key, []).append(val)
    return {key: _stats(v) for key, v in parts.items()}


# ------------------------------------------------------------- 3. per-step cost vs ν
def _lu_solve_time(nu: int, repeats: int = 2000) -> float:
    rng = np.random.default_rng(nu)
    a = rng.normal(size=(nu, nu)) + nu * np.eye(nu)
    b = rng.normal(size=nu)
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(repeats):
            np.linalg.solve(a, b)
        best = min(best, (time.perf_counter() - start) / repeats)
    return best


def _default_loop(nu: int, steps: int, affine_max_modes: int) -> str:
    """The loop ``kernel="auto"`` picks in a fresh process (generalized_alpha_combined)."""
    work = steps * max(nu, 8) ** 2
    if "numba" in _kernels() and work >= integrators.COMPILED_MIN_WORK:
        return "numba"
    return "affine" if nu <= affine_max_modes else "solve"


def per_step(modes: list[int], step_counts: list[int], repeats: int) -> dict:
    rows = []
    motion = _motion()
    saved = integrators.AFFINE_MAX_MODES
    try:
        for nu in modes:
            model = spin_beam(nu, n_elements=max(20, nu))
            lu = _lu_solve_time(nu)
            for steps in step_counts:
                t_end = RISE_TIME * steps / N_STEPS
                dt = RISE_TIME / N_STEPS
                cost: dict[str, list[float]] = {"affine": [], "solve": [], "numba": []}
                loops = [("affine", 10**6), ("solve", 0)]
                if nu > 16 and steps > 2000:  # forming 3ν × 3ν maps: measured on 2000 steps
                    loops = [("solve", 0)]
                    cost["affine"] = [np.nan]
                if "numba" in _kernels():
                    loops.append(("numba", saved))
                else:
                    cost["numba"] = [np.nan]
                for _ in range(repeats):
                    for loop, limit in loops:
                        integrators.AFFINE_MAX_MODES = limit
                        res = simulate_prescribed(
                            model,
                            motion,
                            t_end,
                            dt=dt,
                            output_interval=t_end,
                            kernel="numba" if loop == "numba" else "numpy",
                        )
                        cost[loop].append(res.info["integration_s"] / res.info["n_steps"])
                integrators.AFFINE_MAX_MODES = saved
                ref = simulate_prescribed(
                    model, motion, t_end / 10, dt=dt, output_interval=t_end / 10, path="reference"
                )
                row = {
                    "n_modes": nu,
                    "n_steps": steps,
                    "lu_solve_s": lu,
                    "affine_per_step_s": _stats(cost["affine"]),
                    "solve_per_step_s": _stats(cost["solve"]),
                    "numba_per_step_s": _stats(cost["numba"]),
                    "reference_per_step_s": ref.info["integration_s"] / ref.info["n_steps"],
                    # what kernel="auto" runs in a fresh process (numba not warm yet)
                    "default_loop": _default_loop(nu, steps, saved),
                }
                best = np.nanmin(
                    [row[f"{loop}_per_step_s"]["min"] for loop in ("affine", "solve", "numba")]
                )
                default = row[f"{row['default_loop']}_per_step_s"]["min"]
                row["default_over_lu"] = default / lu
                row["numba_over_lu"] = row["numba_per_step_s"]["min"] / lu
                row["best_over_lu"] = float(best / lu)
                row["reference_over_default"] = row["reference_per_step_s"] / default
                rows.append(row)
                print(
                    f"  ν={nu:3d} steps={steps:6d}: affine {cost['affine'][0] * 1e6:7.1f} µs, "
                    f"solve {cost['solve'][0] * 1e6:7.1f} µs, "
                    f"numba {cost['numba'][0] * 1e6:7.1f} µs, LU {lu * 1e6:6.1f} µs, "
                    f"reference {row['reference_per_step_s'] * 1e6:7.1f} µs",
                    flush=True,
                )
    finally:
        integrators.AFFINE_MAX_MODES = saved
    return {"rows": rows, "affine_max_modes": saved}


# ------------------------------------------------------------- 4. scipy
def scipy_methods(n_steps: int) -> dict:
    model = spin_beam()
    dt = RISE_TIME / n_steps
    kernel = _kernels()[0]
    fast = simulate_prescribed(
        model, _motion(), RISE_TIME, dt=dt, output_interval=0.01, kernel=kernel
    )
    out = {"generalized_alpha_fast_s": fast.info["integration_s"], "kernel": kernel}
    tip_ga = fast.q @ model.phi[-1].T
    for method in ("RK45", "DOP853"):
        res = simulate_prescribed(
            model, _motion(), RISE_TIME, method=method, dt=0.01, rtol=1e-8, atol=1e-10
        )
        tip = res.q @ model.phi[-1].T
        ga_at = np.column_stack([np.interp(res.t, fast.t, tip_ga[:, c]) for c in range(3)])
        out[method] = {
            "integration_s": res.info["integration_s"],
            "n_rhs_evaluations": res.info["n_rhs_evaluations"],
            "over_generalized_alpha": res.info["integration_s"] / fast.info["integration_s"],
            "tip_peak_difference_rel": float(np.max(np.abs(tip - ga_at)) / np.max(np.abs(tip_ga))),
        }
    return out


# ------------------------------------------------------------- 5. free motion
def free_motion(repeats: int, n_steps: int) -> dict:
    import dataclasses

    base = spin_beam(4)
    hub = 0.05 * base.mass * LENGTH**2
    model = dataclasses.replace(base, mass=base.mass * 1.5, inertia=base.inertia + hub * np.eye(3))
    t_end = 5.0
    kw = dict(
        initial_speeds=[0.0, 0.0, 0.0, 0.01, 0.02, 1.0],
        q0=[0.05, 0.0, 0.02, 0.0],
        dt=t_end / n_steps,
    )
    times: dict[str, list[float]] = {"fast": [], "reference": []}
    evals = {}
    for _ in range(repeats):
        for path in ("fast", "reference"):
            elapsed, res = _timed(lambda path=path: simulate_free(model, t_end, path=path, **kw))
            times[path].append(elapsed)
            evals[path] = res.info["n_rhs_evaluations"]
    return {
        "n_steps": n_steps,
        "n_modes": model.n_modes,
        "fast_s": _stats(times["fast"]),
        "reference_s": _stats(times["reference"]),
        "speedup_min_over_min": min(times["reference"]) / min(times["fast"]),
        "n_rhs_evaluations": evals,
    }


# ------------------------------------------------------------- 6. Exudyn
_EXUDYN_WORKER = textwrap.dedent(
    """
    import json, sys, time
    import numpy as np
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.FEM import ObjectFFRFreducedOrderInterface

    data = np.load(sys.argv[1])
    n_steps, repeats = int(sys.argv[2]), int(sys.argv[3])
    nodes, phi, omega, masses = data["nodes"], data["phi"], data["omega"], data["masses"]
    T, OMEGA = float(data["rise_time"]), float(data["final_rate"])

    class Body:  # the FEM data ObjectFFRFreducedOrderInterface reads (lumped nodes)
        def __init__(self):
            m = np.repeat(masses, 3)
            self.M = np.diag(m)
            basis = phi.reshape(-1, phi.shape[-1])
            r = np.linalg.cholesky(basis.T @ self.M @ basis)
            basis = basis @ np.linalg.inv(r.T)  # mass-orthonormal on the lumped nodes
            self.K = self.M @ basis @ np.diag(omega**2) @ basis.T @ self.M
            self.modeBasis = {"matrix": basis}
            self.postProcessingModes = {}
        def GetNodePositionsAsArray(self):
            return nodes
        def GetSurfaceTriangles6(self):
            return []
        def GetSurfaceTriangles(self):
            return []
        def GetMassMatrix(self, sparse=True):
            return self.M
        def GetStiffnessMatrix(self, sparse=True):
            return self.K

    def angle(t):  # integral of Eq. 1
        if t >= T:
            return OMEGA * (t - T / 2.0)
        s = 2 * np.pi * t / T
        return OMEGA / T * (t * t / 2.0 + (T / (2 * np.pi)) ** 2 * (np.cos(s) - 1.0))

    def run():
        t0 = time.perf_counter()
        sc = exu.SystemContainer()
        mbs = sc.AddSystem()
        cms = ObjectFFRFreducedOrderInterface(Body(), rigidBodyNodeType=exu.NodeType.RotationRxyz)
        obj = cms.AddObjectFFRFreducedOrder(mbs)
        ground = mbs.AddNode(eii.NodePointGround())
        mg = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
        for c in range(6):
            mc = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=obj["nRigidBody"], coordinate=c))
            extra = {"offsetUserFunction": lambda mbs, t, item, off: angle(t)} if c == 5 else {}
            mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[mg, mc], **extra))
        sensor = mbs.AddSensor(
            eii.SensorNode(
                nodeNumber=obj["nGenericODE2"], storeInternal=True,
                outputVariableType=exu.OutputVariableType.Coordinates,
            )
        )
        mbs.Assemble()
        s = exu.SimulationSettings()
        s.timeIntegration.numberOfSteps = n_steps
        s.timeIntegration.endTime = T
        s.timeIntegration.generalizedAlpha.spectralRadius = 0.9
        s.timeIntegration.verboseMode = 0
        s.solutionSettings.writeSolutionToFile = False
        s.solutionSettings.sensorsWritePeriod = T / n_steps
        s.displayComputationTime = False
        s.displayStatistics = False
        t1 = time.perf_counter()
        mbs.SolveDynamic(s)
        t2 = time.perf_counter()
        q = mbs.GetSensorStoredData(sensor)[:, 1:]
        tip = q @ cms.modeBasis[-3:, :].T
        return t1 - t0, t2 - t1, float(np.max(np.abs(tip)))

    build, integ, peak = [], [], 0.0
    for _ in range(repeats):
        b, i, peak = run()
        build.append(b); integ.append(i)
    print(json.dumps({"build_s": build, "integration_s": integ, "tip_peak_m": peak,
                      "exudyn_version": exu.__version__}))
    """
)


def _exudyn_python(venv: Path) -> tuple[Path | None, str]:
    python = venv / "bin" / "python"
    if python.is_file():
        ok = subprocess.run([str(python), "-c", "import exudyn"], capture_output=True)
        if ok.returncode == 0:
            return python, "reused"
    try:
        subprocess.run(["/usr/bin/python3", "-m", "venv", str(venv)], check=True, timeout=300)
        proc = subprocess.run(
            [str(python), "-m", "pip", "install", "--quiet", "exudyn"],
            capture_output=True,
            text=True,
            timeout=900,
        )
    except (subprocess.SubprocessError, OSError) as exc:
        return None, f"venv/pip failed: {exc}"
    if proc.returncode != 0:
        return None, f"pip install exudyn failed: {proc.stderr.strip()[-500:]}"
    return python, "installed"


def exudyn_peer(venv: Path, repeats: int, n_steps: int) -> dict:
    python, how = _exudyn_python(venv)
    if python is None:
        return {"skipped": how}
    model = spin_beam()
    n_nodes = model.nodes.shape[0]
    le = LENGTH / (n_nodes - 1)
    masses = np.full(n_nodes, DENSITY * AREA * le)
    masses[[0, -1]] *= 0.5
    with tempfile.TemporaryDirectory(prefix="flexbody-exudyn-") as tmp:
        data = Path(tmp) / "beam.npz"
        np.savez(
            data,
            nodes=model.nodes,
            phi=np.transpose(model.phi, (0, 1, 2)),
            omega=model.omega,
            masses=masses,
            rise_time=RISE_TIME,
            final_rate=FINAL_RATE,
        )
        worker = Path(tmp) / "worker.py"
        worker.write_text(_EXUDYN_WORKER)
        ours: dict[str, list[float]] = {kernel: [] for kernel in _kernels()}
        exu_runs = []
        for _ in range(repeats):  # interleaved with the project's fast path
            proc = subprocess.run(
                [str(python), str(worker), str(data), str(n_steps), "1"],
                capture_output=True,
                text=True,
                timeout=900,
            )
            if proc.returncode != 0:
                return {"skipped": f"exudyn run failed: {proc.stderr.strip()[-800:]}", "venv": how}
            exu_runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
            for kernel in ours:
                res = simulate_prescribed(
                    model, _motion(), RISE_TIME, dt=RISE_TIME / n_steps, kernel=kernel
                )
                ours[kernel].append(res.info["integration_s"])
    exu_integ = [r["integration_s"][0] for r in exu_runs]
    ratios = {
        kernel: {
            "flexbody_fast_integration_s": _stats(v),
            "exudyn_over_flexbody_min": min(exu_integ) / min(v),
            "exudyn_over_flexbody_median": statistics.median(exu_integ) / statistics.median(v),
        }
        for kernel, v in ours.items()
    }
    return {
        "venv": how,
        "venv_path": str(venv),
        "exudyn_version": exu_runs[0]["exudyn_version"],
        "exudyn_integration_s": _stats(exu_integ),
        "exudyn_build_s": _stats([r["build_s"][0] for r in exu_runs]),
        "exudyn_tip_peak_m": exu_runs[0]["tip_peak_m"],
        "flexbody": ratios,
        "n_modes": model.n_modes,
        "n_steps": n_steps,
    }


# ------------------------------------------------------------- summary
def _ms(stats: dict) -> str:
    return f"{stats['min']:.3g} s | {stats['median']:.3g} s"


def summary(result: dict) -> str:
    """The headline numbers of a run as markdown rows (what docs/performance.md quotes)."""
    lines = [f"load average (1 min) per section, before/after: {result['load_average_1min']}"]
    integ = result["integration"]
    for theory in ("present", "conventional"):
        lines.append(
            f"| reference, {theory} | {_ms(integ[f'reference/{theory}']['integration_s'])} |"
        )
        for kernel in integ["kernels"]:
            speed = integ[f"speedup_{theory}_{kernel}"]
            lines.append(
                f"| fast, {kernel}, {theory} | "
                f"{_ms(integ[f'fast-{kernel}/{theory}']['integration_s'])}"
                f" | {speed['min_over_min']:.1f}× (min/min), "
                f"{speed['median_over_median']:.1f}× (median/median) |"
            )
    whole = result["whole_run"]
    lines.append(f"| whole run, plots | {_ms(whole['run_with_plots_s'])} |")
    lines.append(f"| whole run, --no-plots | {_ms(whole['run_no_plots_s'])} |")
    lines.append(
        "split (min): " + ", ".join(f"{k} {v['min']:.3f}" for k, v in whole["split"].items())
    )
    startup = result["numba"].get("startup", {})
    if "total_s" in startup:
        lines.append(f"| numba start-up | {_ms(startup['total_s'])} |")
    lines.append(
        "| ν | steps | affine | solve | numba | LU | reference | auto | auto/LU | numba/LU |"
    )
    for row in result["per_step"]["rows"]:
        cost = [row[f"{loop}_per_step_s"]["min"] * 1e6 for loop in ("affine", "solve", "numba")]
        lines.append(
            f"| {row['n_modes']} | {row['n_steps']} | "
            + " | ".join(f"{c:.1f}" for c in cost)
            + f" | {row['lu_solve_s'] * 1e6:.1f} | {row['reference_per_step_s'] * 1e6:.0f}"
            f" | {row['default_loop']} | {row['default_over_lu']:.2f}"
            f" | {row['numba_over_lu']:.2f} |"
        )
    free = result["free_motion"]
    lines.append(f"free motion: {free['speedup_min_over_min']:.1f}× (min/min)")
    exu = result.get("exudyn", {})
    for kernel, val in exu.get("flexbody", {}).items():
        lines.append(
            f"Exudyn / flexbody ({kernel}): {val['exudyn_over_flexbody_min']:.1f}× (min), "
            f"{val['exudyn_over_flexbody_median']:.1f}× (median)"
        )
    return "\n".join(lines)


# ------------------------------------------------------------- main
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small smoke run")
    parser.add_argument("--out-dir", type=Path, default=REPO / "benchmarks" / "results")
    parser.add_argument(
        "--exudyn-venv", type=Path, default=Path(tempfile.gettempdir()) / "flexbody-exudyn-venv"
    )
    parser.add_argument("--no-exudyn", action="store_true")
    parser.add_argument(
        "--summary", type=Path, metavar="JSON", help="print the summary of an earlier run and exit"
    )
    args = parser.parse_args(argv)
    if args.summary is not None:
        print(summary(json.loads(args.summary.read_text())))
        return 0
    quick = args.quick
    steps = 2000 if quick else N_STEPS
    result: dict = {
        "scene": {
            "length_m": LENGTH,
            "E_Pa": YOUNG,
            "rho_kg_m3": DENSITY,
            "area_m2": AREA,
            "I_m4": SECOND_MOMENT,
            "rise_time_s": RISE_TIME,
            "final_rate_rad_s": FINAL_RATE,
        }
    }
    started = time.perf_counter()
    result["numba"] = {
        "available": "numba" in _kernels(),
        "compiled_min_work": integrators.COMPILED_MIN_WORK,
    }
    loads: dict[str, list[float]] = {}

    def section(name: str, fun):
        before = os.getloadavg()
        out = fun()
        loads[name] = [before[0], os.getloadavg()[0]]  # 1-min load average, before / after
        return out

    print("0. numba start-up (fresh interpreters)", flush=True)
    result["numba"]["startup"] = section("numba_startup", lambda: numba_startup(3))
    print("1. integration, fast vs reference", flush=True)
    result["integration"] = section(
        "integration", lambda: integration(2 if quick else 5, 1 if quick else 2, steps)
    )
    print("2. whole run", flush=True)
    result["whole_run"] = section("whole_run", lambda: whole_run(1 if quick else 3, steps))
    print("3. per-step cost vs modes", flush=True)
    result["per_step"] = section(
        "per_step",
        lambda: per_step(
            [2, 8] if quick else [2, 4, 8, 16, 32, 64],
            [2000] if quick else [2000, 20000],
            1 if quick else 2,
        ),
    )
    print("4. scipy solve_ivp", flush=True)
    result["scipy"] = section("scipy", lambda: scipy_methods(steps))
    print("5. free motion", flush=True)
    result["free_motion"] = section(
        "free_motion", lambda: free_motion(1 if quick else 2, 200 if quick else 1000)
    )
    if not args.no_exudyn:
        print("6. Exudyn ObjectFFRFreducedOrder", flush=True)
        result["exudyn"] = section(
            "exudyn", lambda: exudyn_peer(args.exudyn_venv, 1 if quick else 3, steps)
        )
    result["load_average_1min"] = loads
    result["cpu_count"] = os.cpu_count()
    result["benchmark_wall_s"] = time.perf_counter() - started
    args.out_dir.mkdir(parents=True, exist_ok=True)
    path = args.out_dir / "dynamics-speed.json"
    path.write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    print(summary(result))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
