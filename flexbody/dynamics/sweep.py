"""Parameter sweeps: one scene over a grid of key values, one model, one process.

:func:`plan_sweep` reads the scene (:func:`flexbody.dynamics.scene_file.load_scene_data`),
parses every ``--vary KEY=SPEC`` (:mod:`flexbody.dynamics.sweep_grid`), applies each grid
point to the scene's parsed tables, validates them as a scene file
(:func:`~flexbody.dynamics.scene_file.scene_file_from_data`) and binds them to the one
model (:func:`~flexbody.dynamics.scene.bind_scene`) — every refusal before any
integration, one line each.  :func:`run_sweep` then integrates every grid point under
each of its scene's theories: runs that share the modes, the theory and the time grid
are advanced together by the batched generalized-α loop
(:mod:`flexbody.dynamics.sweep_kernel`, which forms each run's G, K and r from its
frame's motion), the others (no numba, an adaptive method, more than
:data:`BATCH_MAX_MODES` modes, a flagged pivot) one by one on the engine's own loops.
Each run's peaks, stress peaks and verdicts are those of ``flexbody run`` on the same
scene (:func:`~flexbody.dynamics.results.point_displacements`,
:mod:`flexbody.dynamics.stress`, :mod:`flexbody.dynamics.validity`'s checks on the
samples they read, :mod:`flexbody.dynamics.sweep_deflection`), equal to round-off
(tested).
:func:`write_sweep` writes ``sweep.csv`` (and ``sweep.h5`` with the histories).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexbody.core.errors import SceneError
from flexbody.core.model import FlexibleBodyModel

from . import equations as eqs
from . import step_limit
from .scene import THEORY_PRESENT, Scene, bind_scene
from .scene_file import SceneFile, load_scene_data, scene_file_from_data
from .sweep_grid import MAX_POINTS, Vary, apply_point, grid_points, grid_size, parse_vary

__all__ = [
    "SweepPlan",
    "SweepRun",
    "SweepResult",
    "estimate_seconds",
    "format_duration",
    "plan_sweep",
    "run_sweep",
    "sweep_csv_header",
    "write_sweep",
    "MEMORY_FRACTION",
    "BATCH_MAX_MODES",
]

#: A sweep may plan to hold at most this fraction of the memory available now (the
#: rule of a single run too: :data:`flexbody.dynamics.step_limit.MEMORY_FRACTION`).
MEMORY_FRACTION = step_limit.MEMORY_FRACTION
#: Bytes of the kept modal coordinates of one batch (bounds the batch size).
_BATCH_BYTES = 112 * 2**20
#: Bytes of one chunk of the batch's coefficient tables.
_CHUNK_BYTES = 16 * 2**20
#: ``spin`` and ``spin_phase`` of a batch that is not all spin-ups.
_NO_SPIN = np.zeros((0, 5))
_NO_PHASE = np.zeros((1, 3, 1))
#: Scenes per batch at most (the kernel's working matrices stay in the cache).
_MAX_BATCH = 64
#: Above this many modes each run goes alone through the engine's loop.  Measured
#: (benchmarks/sweep_speed.py, 32 spin-ups of the beam, CPU a run-step): batched 0.42 µs
#: at ν = 16 and 3.0 at ν = 32 against 7.2 and 13.7 for the runs alone; with a skew spin
#: axis, whose L is dense, 0.97 and 9.3 against 8.2 and 23.7.
BATCH_MAX_MODES = 32


# ------------------------------------------------------------------ data types
@dataclass(frozen=True, eq=False)
class SweepRun:
    """One grid point under one theory.

    Attributes
    ----------
    index : int
        The grid point (0-based, grid order: the last key fastest).
    values : mapping of str to value
        The point's value of each varied key.
    theory : str
        ``"present"`` or ``"conventional"``.
    peaks : dict of str to float
        Peak over the run of |u| at each output point [length] (NaN without samples).
    peak_stress : dict of str to float
        Peak over the run of the stress measure at each output point with stress shapes
        (:mod:`flexbody.dynamics.stress`, as ``flexbody run`` recovers it): von Mises at a
        point of a solid, the larger surface's von Mises at a point of a shell or membrane,
        the largest fibre stress at a point of a beam [stress]; the largest finite value
        (NaN when none is finite, e.g. a beam section without extreme fibres).  Empty
        when the model holds no stress shapes for the points.
    diverged : bool
        The divergence verdict of this theory (:func:`flexbody.dynamics.validity.divergence_check`).
    diverged_at : float
        When it left the body's scale [time]; NaN when it did not diverge.
    failed : tuple of str
        Names of this theory's verdicts (and the scene's) that are not ``ok`` nor
        ``not checked``, in the order of ``flexbody run``'s verdicts.
    checks : tuple of Check
        Those verdicts.
    kernel : str
        Which loop ran it: ``"batched"``, ``"c"``, ``"numba"``, ``"numpy"`` or the adaptive method.
    t, q, displacement : ndarray or None
        With ``keep_histories``: output times (nt,), modal coordinates (nt, ν) and point
        displacements (nt, n_points, 3) [length].
    """

    index: int
    values: Mapping[str, object]
    theory: str
    peaks: dict[str, float]
    diverged: bool
    diverged_at: float
    failed: tuple[str, ...]
    checks: tuple = ()
    kernel: str = ""
    peak_stress: dict[str, float] = field(default_factory=dict)
    t: np.ndarray | None = None
    q: np.ndarray | None = None
    displacement: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class SweepPlan:
    """A checked sweep: the scene, its grid and every point bound to the one model.

    Attributes
    ----------
    scene : SceneFile
        The scene as written.
    varies : tuple of Vary
    points : tuple of dict
        ``{key: value}`` per grid point, grid order.
    scenes : tuple of Scene
        Each point's scene bound to the model.
    model : FlexibleBodyModel
        The model file, all its modes.
    n_runs : int
        Runs in all (points × theories).
    n_scene_steps : int
        Steps of all runs together.
    estimate_s : float
        Estimated time of the integration and its outputs [s] (:func:`estimate_seconds`).
    keep_histories : bool
    load_sets : tuple of (21,) bool arrays
        The unit load sets each point's motion excites
        (:func:`flexbody.dynamics.pruning.active_load_sets`), grid order.
    """

    scene: SceneFile
    varies: tuple[Vary, ...]
    points: tuple[dict, ...]
    scenes: tuple[Scene, ...]
    model: FlexibleBodyModel
    n_runs: int
    n_scene_steps: int
    estimate_s: float
    keep_histories: bool = False
    load_sets: tuple[np.ndarray, ...] = ()


@dataclass(frozen=True, eq=False)
class SweepResult:
    """All runs of a sweep, grid order, each point's theories primary first.

    Attributes
    ----------
    plan : SweepPlan
    runs : tuple of SweepRun
    info : dict
        ``wall_s`` (integration and outputs), ``batched_runs``, ``single_runs``,
        ``flagged_runs`` (re-run alone after a small pivot).
    """

    plan: SweepPlan
    runs: tuple[SweepRun, ...]
    info: dict = field(default_factory=dict)

    @property
    def point_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.plan.scenes[0].points) if self.plan.scenes else ()

    @property
    def stress_point_names(self) -> tuple[str, ...]:
        """The output points with a stress peak (``<point>_peak_mises``), scene order."""
        have = {name for run in self.runs for name in run.peak_stress}
        return tuple(name for name in self.point_names if name in have)


# ------------------------------------------------------------------ estimate
def estimate_seconds(n_scene_steps: int, n_modes: int, n_runs: int = 0) -> float:
    """Estimated time [s] of ``n_scene_steps`` steps of ν = ``n_modes`` and the outputs
    of ``n_runs`` runs, on one core of this project's machine.

    Measured (``benchmarks/sweep_speed.py``, docs/performance.md "Parameter sweeps"):
    the batched loop costs about 0.06 µs a run-step at ν = 8 and, with a dense step
    matrix, 1 µs at ν = 16 and 9 µs at ν = 32 (the elimination grows as ν³; a sparse
    one, as a planar spin's, is up to 5x cheaper), a run's peaks and verdicts about 1-2 ms
    (4 ms before the second round of issue 32); above :data:`BATCH_MAX_MODES` modes each
    run takes the single-run path.
    """
    if n_modes > BATCH_MAX_MODES:
        per_step = 2.0e-7 + 4.0e-9 * n_modes**2 + 2.0e-10 * n_modes**3
    else:
        per_step = 2.5e-8 + 2.8e-10 * n_modes**3
    return n_scene_steps * per_step + 2e-3 * n_runs


def format_duration(seconds: float) -> str:
    """``0.4 s``, ``12 s``, ``3.5 min``, ``2.1 h``."""
    if seconds < 10:
        return f"{seconds:.2g} s"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def _steps(scene: Scene) -> int:
    return max(1, int(math.ceil(scene.duration / scene.time_step.dt - 1e-9)))


def _kept(scene: Scene, n_steps: int) -> int:
    """Output samples of a run (as ``simulate_prescribed`` keeps them)."""
    interval = scene.integrator.output_interval
    if interval is None:
        return n_steps + 1
    stride = max(1, int(round(interval / (scene.duration / n_steps))))
    return n_steps // stride + 1 + (1 if n_steps % stride else 0)


# ------------------------------------------------------------------ plan
def _describe(point: Mapping[str, object]) -> str:
    def show(value):
        if isinstance(value, list):
            return "[" + ",".join(f"{v:g}" for v in value) + "]"
        if isinstance(value, bool):
            return str(value).lower()
        return f"{value:g}" if isinstance(value, float) else str(value)

    return " ".join(f"{k}={show(v)}" for k, v in point.items())


def plan_sweep(
    scene_path: str | Path,
    vary: Sequence[str | Vary],
    *,
    keep_histories: bool = False,
    model: FlexibleBodyModel | None = None,
) -> SweepPlan:
    """Check a sweep completely before any integration: the scene, the keys, every point.

    Parameters
    ----------
    scene_path : str or Path
        The scene file.
    vary : sequence of str or Vary
        ``KEY=SPEC`` texts (``--vary``) or parsed :class:`Vary`.
    keep_histories : bool
        Keep every run's histories (``sweep.h5``): counted against the memory.
    model : FlexibleBodyModel, optional
        The scene's model (default: read ``[scene] model`` once).

    Raises
    ------
    SceneError
        One line: a bad scene, a bad or repeated key, a bad SPEC, a grid above
        :data:`~flexbody.dynamics.sweep_grid.MAX_POINTS` points (with its estimated
        time), a point whose scene is invalid (the point named), a key value that would
        need another model (``scene.n_modes`` above the model's count), load sets the
        model lacks, or a grid whose kept histories exceed the memory available.
    """
    file, data, source = load_scene_data(scene_path)
    base = scene_file_from_data(file, data, source)
    bound = bind_scene(base, model)
    full = model
    if full is None:
        from flexbody.core.model import read_model

        full = read_model(base.model_path)
    per_run = estimate_seconds(_steps(bound), bound.n_modes, 1)
    per_point = per_run * len(bound.theories)
    varies: list[Vary] = []
    for item in vary:
        if isinstance(item, Vary):
            parsed = item
        else:
            others = max(1, grid_size(varies))
            estimate = (
                f" (the grid would take about {format_duration(per_point * others)} per value "
                "of this key)"
            )
            parsed = parse_vary(item, base.motion_type, estimate=estimate)
        if any(v.key == parsed.key for v in varies):
            raise SceneError(
                f"--vary {parsed.key}: the key is varied twice; fix: give each key once "
                "(a list a,b,c takes any values)"
            )
        varies.append(parsed)
    if not varies:
        raise SceneError(
            "flexbody sweep: no --vary KEY=SPEC given; fix: give at least one, e.g. "
            "--vary motion.final_rate=0:10:21"
        )
    size = grid_size(varies)
    if size > MAX_POINTS:
        shape = " × ".join(str(len(v.values)) for v in varies)
        raise SceneError(
            f"--vary: the grid has {size} points ({shape}), "
            f"above the maximum {MAX_POINTS}; it would take about "
            f"{format_duration(size * per_point)}; fix: fewer values per key, or split the sweep"
        )
    for v in varies:
        if v.key == "scene.n_modes":
            over = [n for n in v.values if isinstance(n, int) and n > full.n_modes]
            if over:
                raise SceneError(
                    f"--vary scene.n_modes: {over[0]} modes would need another model: "
                    f"{base.model_path} has {full.n_modes}; a sweep never rebuilds it; fix: "
                    f"keep n_modes ≤ {full.n_modes}, or build a model with more modes "
                    "([modes] count in its spec) and sweep that"
                )
    points = tuple(grid_points(varies))
    scenes = []
    for point in points:
        try:
            scene_file = scene_file_from_data(file, apply_point(data, point), source)
            scenes.append(bind_scene(scene_file, full))
        except SceneError as exc:
            raise SceneError(f"--vary grid point {_describe(point)}: {exc}") from exc
    load_sets = _check_load_sets(scenes, points)
    _warn_second_order(scenes[0])
    n_runs = sum(len(s.theories) for s in scenes)
    n_scene_steps = sum(_steps(s) * len(s.theories) for s in scenes)
    estimate = sum(
        estimate_seconds(_steps(s) * len(s.theories), s.n_modes, len(s.theories)) for s in scenes
    )
    if keep_histories:
        need = sum(
            _kept(s, _steps(s)) * (1 + s.n_modes + 3 * len(s.points)) * 8 * len(s.theories)
            for s in scenes
        )
        available = step_limit.available_memory()
        if need > MEMORY_FRACTION * available:
            raise SceneError(
                f"--keep-histories: the {n_runs} runs' histories need about {need / 2**30:.2f} GB, "
                f"more than {MEMORY_FRACTION:.0%} of the {available / 2**30:.2f} GB available; "
                "fix: fewer points, a larger [integrator] output_interval, or no "
                "--keep-histories (sweep.csv needs none)"
            )
    return SweepPlan(
        scene=base,
        varies=tuple(varies),
        points=points,
        scenes=tuple(scenes),
        model=full,
        n_runs=n_runs,
        n_scene_steps=n_scene_steps,
        estimate_s=estimate,
        keep_histories=keep_histories,
        load_sets=load_sets,
    )


def _warn_second_order(scene: Scene) -> None:
    """``flexbody run``'s warning for points without second-order matrices, once."""
    import warnings

    from .second_order import MISSING_SECOND_ORDER_HINT, second_order_rows

    if not (scene.second_order and scene.points and THEORY_PRESENT in scene.theories):
        return
    rows = second_order_rows(scene.model, np.array([p.node_index for p in scene.points]))
    lacking = [p.name for p, r in zip(scene.points, rows, strict=True) if r < 0]
    if lacking:
        warnings.warn(
            f"scene file {scene.path}: output points {', '.join(lacking)} have no "
            f"second-order matrices in {scene.model_path}; their displacement is the linear "
            f"modal sum only (no foreshortening): {MISSING_SECOND_ORDER_HINT}",
            stacklevel=3,
        )


def _check_load_sets(scenes: Sequence[Scene], points: Sequence[dict]) -> tuple[np.ndarray, ...]:
    """The load sets each point's motion excites (21,) bool, grid order; refuses a point
    whose present theory needs sets the model lacks (as ``flexbody run`` does)."""
    from .pruning import active_load_sets, missing_load_sets

    out = []
    missing: dict[tuple, list[str]] = {}
    for scene, point in zip(scenes, points, strict=True):
        active = active_load_sets(scene.motion, scene.duration)
        out.append(active)
        if THEORY_PRESENT not in scene.theories:
            continue
        key = (scene.n_modes, tuple(active.tolist()))
        if key not in missing:
            missing[key] = missing_load_sets(scene.model, active)
        if missing[key]:
            raise SceneError(
                f"--vary grid point {_describe(point)}: scene file {scene.path}: the motion "
                f"excites load sets the model {scene.model_path} does not hold: "
                f"{', '.join(missing[key])}; fix: rebuild the model for all sets (`flexbody build "
                "SPEC.toml -o MODEL` without --scene) or keep the grid to motions it holds"
            )
    return tuple(out)


# ------------------------------------------------------------------ run
@dataclass
class _Job:
    point: int
    scene: Scene
    theory: str
    q: np.ndarray | None = None
    t: np.ndarray | None = None
    kernel: str = ""
    spin: tuple[float, np.ndarray] | None = None
    bounds: np.ndarray | None = None


def _group_key(job: _Job) -> tuple:
    s = job.scene
    return (
        job.theory,
        s.n_modes,
        s.integrator.method,
        float(s.time_step.dt),
        float(s.duration),
        float(s.integrator.rho_inf),
        s.integrator.output_interval,
    )


class _Caches:
    """What many grid points share: body terms, Campbell and truncation verdicts."""

    def __init__(self, keep: bool = False) -> None:
        self.keep = keep
        self.terms: dict[tuple, eqs.BodyTerms] = {}
        self.truncation: dict[tuple, object] = {}
        self.size: dict[int, tuple[float, str]] = {}
        self.crossings: dict[tuple, float] = {}
        self.bases: dict[tuple, object] = {}
        self.bounds: dict[int, object] = {}
        self.snaps: dict[tuple, list] = {}
        self.spins: dict[int, tuple[float, np.ndarray]] = {}
        self.buffers: dict[tuple, np.ndarray] = {}

    def buffer(self, name: str, shape: tuple[int, ...]) -> np.ndarray:
        """A work array of ``shape``, the same memory for every batch of that shape (a
        batch's runs are finished, their views of it dropped, before the next starts;
        with kept histories each batch gets its own)."""
        if self.keep:
            return np.empty(shape)
        key = (name, shape)
        if key not in self.buffers:
            self.buffers = {k: b for k, b in self.buffers.items() if k[0] != name}
            self.buffers[key] = np.empty(shape)
        return self.buffers[key]

    def snap_checks(self, scene: Scene) -> list:
        """:func:`flexbody.dynamics.validity.snap_checks`, once per set of output points
        (every grid point has the scene's points; their nodes are the model's)."""
        from .validity import snap_checks

        key = tuple(
            (p.name, p.node_index, tuple(np.asarray(p.requested_position, dtype=float).tolist()))
            for p in scene.points
        )
        if key not in self.snaps:
            self.snaps[key] = snap_checks(scene)
        return list(self.snaps[key])

    def deflection_bounds(self, scene: Scene):
        """:class:`~flexbody.dynamics.sweep_deflection.DeflectionBounds` of the modes."""
        from .sweep_deflection import DeflectionBounds

        if scene.n_modes not in self.bounds:
            self.bounds[scene.n_modes] = DeflectionBounds(scene.model.phi)
        return self.bounds[scene.n_modes]

    def frame_bases(self, scene: Scene, theory: str):
        """:func:`~flexbody.dynamics.sweep_kernel.frame_bases` of the undamped body terms."""
        from .sweep_kernel import frame_bases

        key = (scene.n_modes, theory)
        if key not in self.bases:
            self.bases[key] = frame_bases(self.body_terms(scene, theory, damping=0.0))
        return self.bases[key]

    def body_terms(self, scene: Scene, theory: str, damping: object = None) -> eqs.BodyTerms:
        zeta = scene.damping_ratio if damping is None else damping
        key = (scene.n_modes, theory, repr(zeta))
        if key not in self.terms:
            self.terms[key] = eqs.body_terms(
                scene.model, motion_stiffness=theory == THEORY_PRESENT, damping_ratio=zeta
            )
        return self.terms[key]


def run_sweep(
    plan: SweepPlan,
    *,
    progress: Callable[[int, int, float], None] | None = None,
    batched: bool = True,
) -> SweepResult:
    """Integrate every grid point of ``plan`` under each of its theories.

    Parameters
    ----------
    plan : SweepPlan
        From :func:`plan_sweep`.
    progress : callable ``(runs done, runs in all, elapsed s)``, optional
        Called after each batch (and each single run).
    batched : bool
        False runs every point alone on the engine's loops (the consistency baseline).

    Returns
    -------
    SweepResult
        Runs in grid order, each point's theories primary first.
    """
    from .sweep_kernel import compiled_batched_steps

    start = time.perf_counter()
    caches = _Caches(keep=plan.keep_histories)
    jobs = [
        _Job(i, scene, theory) for i, scene in enumerate(plan.scenes) for theory in scene.theories
    ]
    kernel = compiled_batched_steps() if batched else None
    groups: dict[tuple, list[_Job]] = {}
    for job in jobs:
        groups.setdefault(_group_key(job), []).append(job)
    done = 0
    info = {"batched_runs": 0, "single_runs": 0, "flagged_runs": 0}
    finished: dict[int, SweepRun] = {}
    order = {id(job): n for n, job in enumerate(jobs)}

    def finish(batch: Sequence[_Job]) -> None:
        nonlocal done
        for job in batch:  # the histories are dropped here unless they are kept
            finished[order[id(job)]] = _finish(job, plan, caches)
            job.q = job.t = job.bounds = None
        done += len(batch)
        if progress is not None:
            progress(done, len(jobs), time.perf_counter() - start)

    with np.errstate(over="ignore", invalid="ignore"):
        _campbell_crossings(jobs, caches)
        for group in groups.values():
            scene = group[0].scene
            alone = scene.n_modes > BATCH_MAX_MODES or len(group) < 2
            if kernel is None or scene.integrator.method != "generalized-alpha" or alone:
                for job in group:
                    _run_single(job, caches)
                    info["single_runs"] += 1
                    finish([job])
                continue
            # spin-ups of one rise time side by side: a batch shares Eq. 1's sines
            group = sorted(
                group, key=lambda job: float(getattr(job.scene.motion, "rise_time", 0.0))
            )
            size = _batch_size(scene, len(group))
            for first in range(0, len(group), size):
                batch = group[first : first + size]
                flagged = _run_batch(kernel, batch, caches)
                for job in flagged:
                    _run_single(job, caches)
                info["batched_runs"] += len(batch) - len(flagged)
                info["flagged_runs"] += len(flagged)
                finish(batch)
        runs = tuple(finished[n] for n in range(len(jobs)))
    info["wall_s"] = time.perf_counter() - start
    return SweepResult(plan=plan, runs=runs, info=info)


def _batch_size(scene: Scene, n_jobs: int) -> int:
    nu = scene.n_modes
    rows = _kept(scene, _steps(scene))
    by_memory = max(1, _BATCH_BYTES // max(1, rows * nu * 8))
    by_cache = max(4, 8192 // (nu * nu))
    return int(max(1, min(n_jobs, _MAX_BATCH, by_memory, by_cache)))


def _times(scene: Scene) -> np.ndarray:
    from .integrators import time_grid

    return time_grid(scene.duration, scene.time_step.dt)


def _keep_indices(scene: Scene, times: np.ndarray) -> np.ndarray:
    """The samples ``simulate_prescribed`` keeps (its output stride)."""
    from .simulate import _output_stride  # the same stride, and its warning

    stride = _output_stride(scene.integrator.output_interval, float(times[1] - times[0]))
    idx = np.arange(0, times.shape[0], stride)
    if idx[-1] != times.shape[0] - 1:
        idx = np.append(idx, times.shape[0] - 1)
    return idx


def _run_single(job: _Job, caches: _Caches) -> None:
    """One run on the engine's own path (what ``flexbody run`` does for this theory)."""
    from .simulate import simulate_prescribed

    s = job.scene
    settings = s.integrator
    result = simulate_prescribed(
        s.model,
        s.motion,
        s.duration,
        motion_stiffness=job.theory == THEORY_PRESENT,
        method=settings.method,
        dt=s.time_step.dt,
        rho_inf=settings.rho_inf,
        rtol=settings.rtol,
        atol=settings.atol,
        damping_ratio=s.damping_ratio,
        output_interval=settings.output_interval,
    )
    job.t, job.q = result.t, result.q
    job.kernel = result.info.get("kernel", settings.method)


def _run_batch(kernel, batch: list[_Job], caches: _Caches) -> list[_Job]:
    """Advance ``batch`` (same modes, theory, time grid) together; returns flagged jobs."""
    from .integrators import generalized_alpha_parameters
    from .motion import SpinUp
    from .sweep_deflection import sample_bounds
    from .sweep_kernel import (
        active_monomials,
        fill_pattern,
        monomials,
        motion_frame_table,
        spin_up_tables,
    )

    scene = batch[0].scene
    theory = batch[0].theory
    nu = scene.n_modes
    nb = len(batch)
    times = _times(scene)
    keep = _keep_indices(scene, times)
    par = generalized_alpha_parameters(scene.integrator.rho_inf)
    params = np.array([par.alpha_m, par.alpha_f, par.gamma, par.beta])
    steps = np.diff(times)
    t_f = times[1:] - par.alpha_f * steps
    bases = caches.frame_bases(scene, theory)
    g_diag = np.empty((nu, nb))
    for s, job in enumerate(batch):
        g_diag[:, s] = caches.body_terms(job.scene, theory).damping
    # at rest: q = q̇ = 0 and q̈ = r(t₀)
    start = motion_frame_table([job.scene.motion for job in batch], times[:1])[0]
    x = np.zeros((3 * nu, nb))
    x[2 * nu :] = bases.r_frame.T @ monomials(start.T).T
    slot = np.full(times.shape[0], -1, dtype=np.int64)
    slot[keep] = np.arange(keep.shape[0])
    out = caches.buffer("q", (nb, keep.shape[0], nu))
    limits = caches.deflection_bounds(scene)
    known = caches.buffer("bounds", (nb, keep.shape[0], 3))
    if slot[0] >= 0:
        out[:, slot[0]] = x[:nu].T
        known[:, slot[0]] = sample_bounds(limits, x[:nu].T)
    flags = np.zeros(nb, dtype=np.int64)
    # the C loop reads C-contiguous float64 / int64 buffers only (numba takes any layout)
    reach = np.ascontiguousarray(limits.reach, dtype=float)
    star = np.ascontiguousarray(limits.star, dtype=float)
    chunk = max(256, _CHUNK_BYTES // (8 * nb * 9))
    motions = [job.scene.motion for job in batch]
    spin_ups = all(type(motion) is SpinUp for motion in motions)
    for first in range(0, times.shape[0] - 1, chunk):
        last = min(times.shape[0] - 1, first + chunk)
        t = t_f[first:last]
        if spin_ups:  # the loop forms Eq. 1 itself from its transcendental part
            spin, spin_group, spin_phase = spin_up_tables(motions, t)
            table = np.zeros((1, 9, nb))
            turning = np.any((spin[:, :3] != 0.0) & (spin[:, 3:4] != 0.0), axis=0)
            excited = np.concatenate([np.zeros(3, dtype=bool), turning, turning])
        else:
            table = motion_frame_table(motions, t)
            spin, spin_group, spin_phase = _NO_SPIN, np.zeros(nb, dtype=np.int64), _NO_PHASE
            excited = np.any(table != 0.0, axis=(0, 2))
        # the monomials this chunk excites (one zero throughout changes no sum)
        g_on, k_on, r_on = active_monomials(bases, excited)
        pattern = fill_pattern(bases, g_on, k_on)
        kernel(
            g_diag,
            bases.g_frame,
            bases.k_const,
            bases.k_frame,
            bases.r_frame,
            g_on,
            k_on,
            r_on,
            pattern,
            table,
            spin,
            spin_group,
            spin_phase,
            np.ascontiguousarray(steps[first:last]),
            params,
            x,
            slot[first + 1 : last + 1],
            out,
            flags,
            reach,
            star,
            float(limits.norm),
            known,
        )
    flagged = []
    for s, job in enumerate(batch):
        if flags[s]:
            flagged.append(job)
            continue
        job.t = times[keep]
        job.q = out[s]
        job.bounds = known[s]
        job.kernel = "batched"
    return flagged


# ------------------------------------------------------------------ outputs
def _axis_key(axis: np.ndarray) -> tuple:
    return tuple(np.round(np.asarray(axis, dtype=float), 12).tolist())


def _campbell_crossings(jobs: Sequence[_Job], caches: _Caches) -> None:
    """One Campbell search per (modes, theory, spin axis), up to the grid's largest peak.

    :func:`flexbody.dynamics.validity.campbell_crossing` with one more refinement than a
    single run's search (resolution 2 Ω_max / 40⁵), so each point's crossing is resolved
    at least as finely as its own run resolves it.
    """
    from .validity import CAMPBELL_SEARCH_FACTOR, campbell_crossing, peak_spin

    largest: dict[tuple, tuple[float, Scene, np.ndarray]] = {}
    for job in jobs:
        if job.point not in caches.spins:  # the point's motion: both theories share it
            caches.spins[job.point] = peak_spin(job.scene.motion, job.scene.duration)
        job.spin = caches.spins[job.point]
        peak, axis = job.spin
        key = (job.scene.n_modes, job.theory, _axis_key(axis))
        if peak > largest.get(key, (0.0,))[0]:
            largest[key] = (peak, job.scene, axis)
    for key, (peak, scene, axis) in largest.items():
        caches.crossings[key] = campbell_crossing(
            scene.model,
            axis,
            CAMPBELL_SEARCH_FACTOR * peak,
            motion_stiffness=key[1] == THEORY_PRESENT,
            n_refine=5,
        )


def _checks(
    job: _Job,
    caches: _Caches,
    full: FlexibleBodyModel,
    load_sets: np.ndarray | None = None,
) -> list:
    """This theory's verdicts of ``flexbody run`` (and the scene's truncation verdict)."""
    from . import validity as v
    from .pruning import active_load_sets
    from .sweep_deflection import deflection_samples

    scene = job.scene
    model = scene.model
    primary = scene.primary_theory
    if scene.n_modes not in caches.size:
        caches.size[scene.n_modes] = v.body_size(model.nodes, model.phi, model.psi)
    size, _ = caches.size[scene.n_modes]
    # the samples of max_nodal_deflection its two verdicts read (sweep_deflection)
    limits = caches.deflection_bounds(scene)
    rows, deflection = deflection_samples(limits, job.q, size, job.bounds)
    t = job.t[rows]
    peak, axis = job.spin
    crossing = caches.crossings.get((scene.n_modes, job.theory, _axis_key(axis)))
    checks = [
        v.campbell_check(
            model, axis, peak, job.theory, primary, model.units.time, crossing=crossing
        )
    ]
    divergence = v.divergence_check(t, deflection, size, job.theory, primary, campbell=checks[0])
    checks.append(divergence)
    if divergence.status == v.STATUS_DIVERGED:
        text = "beyond the first-order range: the response diverged (see divergence)"
        checks.append(v.Check("deflection_range", job.theory, v.STATUS_WARNING, text, {}))
    else:
        checks.append(v.range_check(t, deflection, size, job.theory))
    active = load_sets if load_sets is not None else active_load_sets(scene.motion, scene.duration)
    key = (scene.n_modes, tuple(active.tolist()), scene.tolerance)
    if key not in caches.truncation:
        caches.truncation[key] = v._truncation(scene, active, full)
    checks.append(caches.truncation[key])
    return checks


def _finish(job: _Job, plan: SweepPlan, caches: _Caches) -> SweepRun:
    from . import validity as v
    from .results import point_displacements

    scene = job.scene
    nodes = np.array([p.node_index for p in scene.points], dtype=int)
    with_u2 = scene.second_order and job.theory == THEORY_PRESENT
    displacement = point_displacements(scene.model, nodes, job.q, second_order=with_u2)
    second = None
    if with_u2:
        second = displacement - point_displacements(scene.model, nodes, job.q, second_order=False)
    norms = _norms(displacement)  # (nt, p) |u|
    if displacement.shape[0]:
        peaks = np.max(norms, axis=0)
    else:
        peaks = np.full(len(scene.points), np.nan)
    load_sets = plan.load_sets[job.point] if plan.load_sets else None
    checks = _checks(job, caches, plan.model, load_sets)
    # the same per-point verdicts as a run alone (validity.point_checks while the theory
    # is bounded, snap_checks)
    if all(c.status != v.STATUS_DIVERGED for c in checks):
        rows = _range_rows(displacement, second, None if second is not None else norms)
        part = None if second is None else second[rows]
        checks += v.point_checks(
            scene, job.theory, displacement[rows], part, scene.motion, spin=job.spin
        )
    checks += caches.snap_checks(scene)
    # the scene's truncation verdict after the point verdicts, where `flexbody run` has it
    checks = [c for c in checks if c.name != "truncation"] + [
        c for c in checks if c.name == "truncation"
    ]
    peak_stress, stress_checks = _stress(job, nodes)
    checks += stress_checks
    if getattr(scene, "bodies", None) is not None:  # [[bodies]]: as flexbody run
        from .bodies_verdict import placement_checks

        checks += placement_checks(scene)
    divergence = next(c for c in checks if c.name == "divergence")
    diverged = divergence.status == v.STATUS_DIVERGED
    failed = tuple(c.name for c in checks if c.status in (v.STATUS_WARNING, v.STATUS_DIVERGED))
    keep = plan.keep_histories
    return SweepRun(
        index=job.point,
        values=plan.points[job.point],
        theory=job.theory,
        peaks={p.name: float(x) for p, x in zip(scene.points, peaks, strict=True)},
        diverged=diverged,
        diverged_at=float(divergence.values["left_scale_time"]) if diverged else float("nan"),
        failed=failed,
        checks=tuple(checks),
        kernel=job.kernel,
        peak_stress=peak_stress,
        t=job.t if keep else None,
        q=job.q if keep else None,
        displacement=displacement if keep else None,
    )


def _range_rows(
    displacement: np.ndarray, second: np.ndarray | None, linear_norms: np.ndarray | None = None
) -> np.ndarray:
    """The samples :func:`flexbody.dynamics.point_range.point_ranges` reads.

    It judges each point by its largest linear deflection and its largest second-order
    part over the samples where every point's linear displacement is finite; those
    samples (at most two a point, sorted) give it the same numbers as the whole history.
    ``linear_norms`` (nt, p): ``|u|`` of the linear part when the caller has it.
    """
    linear = displacement if second is None else displacement - second
    if linear.shape[0] == 0 or linear.shape[1] == 0:
        return np.arange(linear.shape[0])
    if linear_norms is None:
        linear_norms = _norms(linear)
    if np.isfinite(linear).all():  # the usual case: every sample, no index copies
        picks = set(np.argmax(linear_norms, axis=0).tolist())
        if second is not None:
            picks |= set(np.argmax(_norms(second), axis=0).tolist())
        return np.array(sorted(picks), dtype=int)
    finite = np.flatnonzero(np.all(np.isfinite(linear), axis=(1, 2)))
    if finite.size == 0:
        return finite
    picks = set(finite[np.argmax(linear_norms[finite], axis=0)].tolist())
    if second is not None:
        norms = _norms(second[finite])
        picks |= set(finite[np.argmax(norms, axis=0)].tolist())
    return np.array(sorted(picks), dtype=int)


def _norms(vectors: np.ndarray) -> np.ndarray:
    """``|v|`` over the last axis (3) of ``vectors``: the numbers of
    ``np.linalg.norm(vectors, axis=-1)`` (the same squares added in the same order),
    4x faster."""
    x, y, z = vectors[..., 0], vectors[..., 1], vectors[..., 2]
    with np.errstate(over="ignore", invalid="ignore"):
        return np.sqrt(x * x + y * y + z * z)


def _stress(job: _Job, nodes: np.ndarray) -> tuple[dict[str, float], list]:
    """The stress peaks at the output points and the stress verdicts of one run.

    Exactly ``flexbody run``'s recovery (:func:`flexbody.dynamics.results.run_scene`):
    ``A_k`` at the kept output times (:func:`~flexbody.dynamics.stress.
    load_coefficient_history`), :func:`~flexbody.dynamics.stress.point_stresses` (and the
    whole-body peak where the model holds its shapes) and the two verdicts of
    :func:`~flexbody.dynamics.stress_verdicts.with_stress_verdicts`.
    """
    from .stress import body_stress_peak, load_coefficient_history, point_stresses
    from .stress_verdicts import quasi_static_check, yield_check

    scene = job.scene
    model = scene.model
    has_points = bool(model.stress) and nodes.size > 0
    if not has_points and model.stress_field is None:
        return {}, []
    names = [p.name for p in scene.points]
    t = np.asarray(job.t, dtype=float)
    coefficients = load_coefficient_history(scene.motion, t)
    stresses = point_stresses(model, names, nodes, job.q, coefficients) if has_points else ()
    body = body_stress_peak(model, job.q, coefficients) if model.stress_field is not None else None
    peaks: dict[str, float] = {}
    for entry in stresses:
        for j, name in enumerate(entry.points):
            history = entry.measure[:, j]
            finite = history[np.isfinite(history)]
            peaks[name] = float(finite.max()) if finite.size else float("nan")
    if not stresses and body is None:
        return peaks, []
    checks = [yield_check(stresses, t, job.theory, model.units.stress, body)]
    if stresses:
        checks.append(
            quasi_static_check(
                stresses,
                t,
                coefficients,
                float(model.omega.max()),
                scene.tolerance,
                job.theory,
                model.units.time,
            )
        )
    return peaks, checks


# ------------------------------------------------------------------ files
def sweep_csv_header(result: SweepResult) -> list[str]:
    """``<key>…, theory, <point>_peak…, <point>_peak_mises…, diverged, diverged_at,
    verdicts`` (``_peak_mises`` for the points with stress shapes only)."""
    keys = [v.key for v in result.plan.varies]
    peaks = [f"{name}_peak" for name in result.point_names]
    peaks += [f"{name}_peak_mises" for name in result.stress_point_names]
    return keys + ["theory"] + peaks + ["diverged", "diverged_at", "verdicts"]


def _cell(value: object) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_cell(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


def sweep_rows(result: SweepResult) -> list[list[str]]:
    """The rows of ``sweep.csv`` as text cells (header :func:`sweep_csv_header`)."""
    rows = []
    for run in result.runs:
        row = [_cell(run.values[v.key]) for v in result.plan.varies]
        row.append(run.theory)
        row += [f"{run.peaks[name]:.17g}" for name in result.point_names]
        row += [
            f"{run.peak_stress.get(name, float('nan')):.17g}" for name in result.stress_point_names
        ]
        row.append("true" if run.diverged else "false")
        row.append(f"{run.diverged_at:.17g}" if run.diverged else "")
        row.append(";".join(run.failed))
        rows.append(row)
    return rows


def write_sweep(outdir: str | os.PathLike, result: SweepResult) -> dict[str, Path]:
    """Write ``sweep.csv`` (and ``sweep.h5`` when the histories were kept) into ``outdir``.

    Both are replaced atomically, only after every one has been written.

    Returns
    -------
    dict of str to Path
        File name → path written.
    """
    import csv

    from flexbody.core.atomic import AtomicFileSet

    with AtomicFileSet(outdir) as files:
        with open(files.temporary("sweep.csv"), "w", newline="") as handle:
            writer = csv.writer(handle, lineterminator="\n")
            writer.writerow(sweep_csv_header(result))
            writer.writerows(sweep_rows(result))
        if result.plan.keep_histories:
            _write_h5(files.temporary("sweep.h5"), result)
    return dict(files.written)


def _write_h5(path: Path, result: SweepResult) -> None:
    import h5py

    plan = result.plan
    units = plan.model.units
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "flexbody-sweep"
        f.attrs["format_version"] = "1.0"
        f.attrs["scene_file"] = str(plan.scene.path)
        f.attrs["model_path"] = str(plan.scene.model_path)
        f.attrs["scene_toml"] = plan.scene.source
        f.attrs["keys"] = np.array([v.key for v in plan.varies], dtype=h5py.string_dtype())
        f.attrs["points"] = np.array(list(result.point_names), dtype=h5py.string_dtype())
        for run in result.runs:
            g = f.require_group(f"{run.index:06d}")
            for key, value in run.values.items():
                g.attrs[key] = np.asarray(value) if not isinstance(value, str) else value
            h = g.create_group(run.theory)
            h.create_dataset("t", data=run.t).attrs["units"] = units.time
            h.create_dataset("q", data=run.q).attrs["units"] = f"sqrt({units.mass})*{units.length}"
            d = h.create_dataset("point_displacement", data=run.displacement)
            d.attrs["units"] = units.length
            d.attrs["frame"] = "B"
