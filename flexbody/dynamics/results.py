"""Running a scene and writing its results (HDF5 + CSV).

:func:`run_scene` runs :func:`flexbody.dynamics.simulate.simulate_prescribed` for the
scene's theory (or both theories when ``compare = true``) and computes the
elastic displacement and the stress (:mod:`flexbody.dynamics.stress`) of every output
point; :func:`write_results` writes ``results.h5`` and the CSV files atomically.  The
file layout is documented in ``docs/scene-format.md`` (section "Output files").
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from flexbody.core.atomic import AtomicFileSet
from flexbody.core.errors import SceneError
from flexbody.core.model import FlexibleBodyModel

from .motion import ConstantRates, SpinUp, TabulatedMotion
from .scene import THEORY_CONVENTIONAL, THEORY_PRESENT, Scene
from .second_order import (
    MISSING_SECOND_ORDER_HINT,
    second_order_displacements,
    second_order_rows,
)
from .simulate import SimulationResult, simulate_prescribed
from .stress import (
    MISSING_STRESS_HINT,
    BodyStressPeak,
    PointStress,
    body_stress_peak,
    load_coefficient_history,
    point_stresses,
    stress_column_names,
    stress_table,
)
from .stress_verdicts import with_stress_verdicts
from .validity import RunVerdicts, assess_scene_run, write_verdicts

__all__ = [
    "RESULTS_FORMAT_NAME",
    "RESULTS_FORMAT_VERSION",
    "TheoryRun",
    "SceneRun",
    "point_displacements",
    "run_scene",
    "write_results",
    "results_csv_header",
]

RESULTS_FORMAT_NAME = "flexbody-results"
RESULTS_FORMAT_VERSION = "1.0"
_COMPONENTS = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class TheoryRun:
    """One simulation of a scene under one theory.

    Attributes
    ----------
    theory : str
        ``"present"`` (with motion stiffness) or ``"conventional"`` (without).
    result : SimulationResult
        The engine's output.
    point_displacement : (nt, n_points, 3) ndarray
        Elastic displacement of each output point's node, B components (in a
        ``[[bodies]]`` scene the point's own body frame, ``Rᵀ u``) [model length unit]:
        ``Σ_j φ_j(node) q_j`` plus, where the model holds the point's matrices and the
        scene asks for it (present theory), the second-order term
        ``−½ qᵀ S_P,e q`` (:mod:`flexbody.dynamics.second_order`).
    second_order_displacement : (nt, n_points, 3) ndarray or None
        That second-order part alone (zeros for points without matrices);
        None when the scene turned it off and for the conventional theory
        (which is the theory without ``u₂``).
    stress : tuple of PointStress
        The stress at the output points that have stress shapes, one entry per kind
        (:mod:`flexbody.dynamics.stress`); empty when the model has none.
    body_stress : BodyStressPeak or None
        The largest element-averaged von Mises stress over the whole body, where and when
        (models with whole-body stress shapes).
    """

    theory: str
    result: SimulationResult
    point_displacement: np.ndarray
    second_order_displacement: np.ndarray | None = None
    stress: tuple[PointStress, ...] = ()
    body_stress: BodyStressPeak | None = None

    @property
    def peak_displacement(self) -> np.ndarray:
        """(n_points,) maximum over time of ``|u|`` [length] (NaN if no samples)."""
        if self.point_displacement.shape[0] == 0:
            return np.full(self.point_displacement.shape[1], np.nan)
        return np.max(np.linalg.norm(self.point_displacement, axis=2), axis=0)


@dataclass(frozen=True, eq=False)
class SceneRun:
    """All simulations of one scene.

    Attributes
    ----------
    scene : Scene
    runs : mapping of str to TheoryRun
        Keyed by theory, the scene's primary theory first.
    verdicts : RunVerdicts or None
        Validity of the run (:mod:`flexbody.dynamics.validity`).
    """

    scene: Scene
    runs: Mapping[str, TheoryRun]
    verdicts: RunVerdicts | None = None

    @property
    def primary(self) -> TheoryRun:
        """The run of ``scene.primary_theory``."""
        return self.runs[self.scene.primary_theory]


def point_displacements(
    model: FlexibleBodyModel,
    node_indices: np.ndarray,
    q: np.ndarray,
    *,
    second_order: bool = True,
) -> np.ndarray:
    """Elastic displacement of selected nodes, ``u = φ[node] @ q`` (+ second order).

    Parameters
    ----------
    model : FlexibleBodyModel
        ν modes.
    node_indices : (n_points,) int array
        Indices into ``model.nodes``.
    q : (nt, ν) ndarray
        Modal coordinates [√mass·length].
    second_order : bool
        Add ``−½ qᵀ S_P,e q`` for the nodes whose matrices the model holds
        (nodes without them get the linear part only; see
        :func:`flexbody.dynamics.second_order.second_order_rows`).

    Returns
    -------
    (nt, n_points, 3) ndarray
        B components [length].
    """
    idx = np.asarray(node_indices, dtype=int).reshape(-1)
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != model.n_modes:
        raise ValueError(f"q must have shape (nt, {model.n_modes}), got {q.shape}")
    # one matrix product (t, ν) @ (ν, 3p): 3x faster than the einsum over the same sums
    linear = (q @ model.phi[idx].reshape(-1, model.n_modes).T).reshape(q.shape[0], idx.size, 3)
    if second_order:
        linear = linear + _second_order_part(model, idx, q)
    return linear


def _second_order_part(model: FlexibleBodyModel, idx: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(nt, p, 3) second-order displacement of the nodes ``idx`` (zeros where none)."""
    rows = second_order_rows(model, idx)
    out = np.zeros((q.shape[0], idx.size, 3))
    have = rows >= 0
    if np.any(have):
        out[:, have] = second_order_displacements(model.second_order_matrices[rows[have]], q)
    return out


def run_scene(scene: Scene) -> SceneRun:
    """Simulate ``scene`` under its theory, or both theories if ``scene.compare``.

    Returns
    -------
    SceneRun
        Results in ``scene.theories`` order (primary first).

    Raises
    ------
    SceneError
        If the engine rejects the settings (prefixed with the scene file).
    """
    nodes = np.array([p.node_index for p in scene.points], dtype=int)
    settings = scene.integrator
    if THEORY_PRESENT in scene.theories:
        from .pruning import active_load_sets, missing_load_sets

        missing = missing_load_sets(scene.model, active_load_sets(scene.motion, scene.duration))
        if missing:
            raise SceneError(
                f"scene file {scene.path}: the motion excites load sets the model "
                f"{scene.model_path} does not hold: {', '.join(missing)}; fix: rebuild the model "
                f"for this scene (`flexbody build SPEC.toml -o MODEL --scene {scene.path}`) "
                "or without --scene to compute all sets"
            )
    if scene.second_order and scene.points and THEORY_PRESENT in scene.theories:
        rows = second_order_rows(scene.model, nodes)
        lacking = [p.name for p, r in zip(scene.points, rows, strict=True) if r < 0]
        if lacking:
            warnings.warn(
                f"scene file {scene.path}: output points {', '.join(lacking)} have no "
                f"second-order matrices in {scene.model_path}; their displacement is the linear "
                f"modal sum only (no foreshortening): {MISSING_SECOND_ORDER_HINT}",
                stacklevel=2,
            )
    _warn_points_without_stress(scene, nodes)
    names = [p.name for p in scene.points]
    runs: dict[str, TheoryRun] = {}
    # a diverging theory overflows: its verdict (flexbody.dynamics.validity) says so, numpy need not
    with np.errstate(over="ignore", invalid="ignore"):
        for theory in scene.theories:
            try:
                if scene.is_free:  # B's motion an unknown (flexbody.dynamics.free_scene)
                    result = _run_free(scene, theory)
                else:
                    result = simulate_prescribed(
                        scene.model,
                        scene.motion,
                        scene.duration,
                        motion_stiffness=(theory == THEORY_PRESENT),
                        method=settings.method,
                        dt=scene.time_step.dt,
                        rho_inf=settings.rho_inf,
                        rtol=settings.rtol,
                        atol=settings.atol,
                        damping_ratio=scene.damping_ratio,
                        output_interval=settings.output_interval,
                    )
            except SceneError as exc:
                raise SceneError(f"scene file {scene.path}: {theory} theory: {exc}") from exc
            linear = point_displacements(scene.model, nodes, result.q, second_order=False)
            # u₂ belongs to the motion-stiffness theory; the conventional theory drops it
            # (docs/theory.md §2), so its points carry the linear modal sum only.
            with_u2 = scene.second_order and theory == THEORY_PRESENT
            # (a point whose deflection is too large for the small-deflection theory is a
            # verdict: point_range, flexbody.dynamics.point_range)
            second = _second_order_part(scene.model, nodes, result.q) if with_u2 else None
            if scene.point_axes is not None:  # [[bodies]]: each point in its body's frame
                linear = _in_body_frames(scene.point_axes, linear)
                second = None if second is None else _in_body_frames(scene.point_axes, second)
            stresses, body = (), None
            if (scene.model.stress and nodes.size) or scene.model.stress_field is not None:
                from .free_scene import motion_of_run  # a free run's own B motion

                coefficients = load_coefficient_history(motion_of_run(scene, result), result.t)
                if scene.model.stress and nodes.size:
                    stresses = point_stresses(scene.model, names, nodes, result.q, coefficients)
                if scene.model.stress_field is not None:
                    body = body_stress_peak(scene.model, result.q, coefficients)
            runs[theory] = TheoryRun(
                theory=theory,
                result=result,
                point_displacement=linear if second is None else linear + second,
                second_order_displacement=second,
                stress=stresses,
                body_stress=body,
            )
        verdicts = with_stress_verdicts(assess_scene_run(scene, runs), scene, runs)
    placement = []
    if getattr(scene, "bodies", None) is not None:  # [[bodies]]: bodies_overlap
        from .bodies_verdict import placement_checks  # (the placement, imported only here)

        placement = placement_checks(scene)
    if placement:
        verdicts = dataclasses.replace(verdicts, checks=verdicts.checks + tuple(placement))
    return SceneRun(scene=scene, runs=runs, verdicts=verdicts)


def _in_body_frames(axes: np.ndarray, displacement: np.ndarray) -> np.ndarray:
    """``Rᵀ u`` per point: (nt, p, 3) B components → each point's body frame.

    ``axes`` (p, 3, 3) holds each point's body axes as columns in B."""
    return np.einsum("pba,tpb->tpa", axes, displacement)


def _points_frame(scene: Scene) -> str:
    """``frame`` attribute of the point displacements: B, or each body's own."""
    return "B" if scene.point_axes is None else "body"


def _write_bodies(f: h5py.File, scene: Scene) -> None:
    """``/bodies``: names, model files, attachment frames, modes and points of each body."""
    layout = scene.bodies
    g = f.create_group("bodies")
    g.create_dataset("name", data=np.array(layout.names, dtype=h5py.string_dtype()))
    g.create_dataset(
        "model_path",
        data=np.array([str(b.model_path) for b in scene.file.bodies], dtype=h5py.string_dtype()),
    )
    g.create_dataset("position", data=layout.positions).attrs["units"] = scene.model.units.length
    g.create_dataset("axes", data=layout.axes).attrs["layout"] = "columns b1, b2, b3 in B"
    g.create_dataset("node_offset", data=layout.node_offsets)
    for name, modes in zip(layout.names, layout.mode_indices, strict=True):
        g.create_dataset(f"modes/{name}", data=np.asarray(modes, dtype=np.int64))
    owner = [layout.names[layout.body_of_node(p.node_index)] for p in scene.points]
    g.create_dataset("point_body", data=np.array(owner, dtype=h5py.string_dtype()))


def _warn_points_without_stress(scene: Scene, nodes: np.ndarray) -> None:
    """Say which output points get no stress columns, and why."""
    if not scene.points:
        return
    model = scene.model
    if not model.stress:
        if not model.build.spec_path:
            return  # a model from arrays or another code's matrices: no stresses to expect
        warnings.warn(
            f"scene file {scene.path}: the model {scene.model_path} holds no stress shapes, so "
            f"the results have no stress columns: {MISSING_STRESS_HINT}",
            stacklevel=3,
        )
        return
    reasons = {int(n): g.reason for g in model.stress if g.kind == "none" for n in g.nodes}
    covered = set(model.stress_nodes.tolist())
    for point, node in zip(scene.points, nodes, strict=True):
        if int(node) in reasons:
            why = reasons[int(node)]
        elif int(node) not in covered:
            why = f"the model has no stress shapes there: {MISSING_STRESS_HINT}"
        else:
            continue
        warnings.warn(
            f"scene file {scene.path}: output point {point.name} has no stress columns ({why})",
            stacklevel=3,
        )


def _run_free(scene: Scene, theory: str) -> SimulationResult:
    """One theory of a free scene; warns when the run's spin needed a smaller step."""
    from .free_scene import simulate_theory, step_warning

    result = simulate_theory(scene, theory == THEORY_PRESENT)
    warning = step_warning(scene, result)
    if warning is not None:
        warnings.warn(warning, stacklevel=3)
    return result


def results_csv_header(scene: Scene, run: TheoryRun | None = None) -> list[str]:
    """Column names of the results CSV: ``t``, ``<point>_x, <point>_y, <point>_z``, then
    each point's stress columns (``<point>_s11 … _s12, _mises`` for solids,
    ``<point>_N, _Q2, _Q3, _T, _M2, _M3, _fibre_max`` for beams, ``<point>_top_s11 …
    _top_mises, _bot_s11 … _bot_mises`` for shells) where ``run`` has them, and for a free
    scene B's state and the hold loads (:func:`flexbody.dynamics.free_scene.free_column_names`)."""
    columns = ["t"] + [f"{p.name}_{c}" for p in scene.points for c in _COMPONENTS]
    if run is not None:
        columns += stress_column_names(run.stress, [p.name for p in scene.points])
    if scene.is_free:
        from .free_scene import free_column_names

        columns += free_column_names(scene.motion)
    return columns


#: Rows formatted per write of a results CSV.
_CSV_BLOCK_ROWS = 2**14


def _write_csv(path: Path, scene: Scene, run: TheoryRun) -> None:
    t = np.asarray(run.result.t, dtype=float)
    parts = [t, run.point_displacement.reshape(t.size, -1)]
    n_exact = 1 + 3 * len(scene.points)  # t and the displacements
    stresses = stress_table(run.stress, [p.name for p in scene.points])
    if stresses.size:
        parts.append(stresses)
    n_stress = stresses.shape[1] if stresses.size else 0
    if scene.is_free:
        from .free_scene import free_columns

        parts.append(free_columns(scene.motion, run.result)[1])
    table = np.column_stack(parts)
    # the bytes of np.savetxt(fmt="%.17g", delimiter=",", comments=""), formatted from
    # Python floats in one join (savetxt formats numpy scalars row by row: 3x slower)
    # (blocks of rows keep the memory of the text bounded for any run length); the
    # stress columns carry 9 significant digits (2.6x faster to format than 17, and a
    # thousand times finer than the recovery's accuracy; results.h5 holds them all)
    n_free = table.shape[1] - n_exact - n_stress  # B's state and hold loads: full digits
    row = ",".join(["%.17g"] * n_exact + ["%.9g"] * n_stress + ["%.17g"] * n_free) + "\n"
    with open(path, "w") as handle:
        handle.write(",".join(results_csv_header(scene, run)) + "\n")
        for start in range(0, table.shape[0], _CSV_BLOCK_ROWS):
            block = table[start : start + _CSV_BLOCK_ROWS].tolist()
            handle.write("".join([row % tuple(values) for values in block]))


def _set_attr(attrs: h5py.AttributeManager, key: str, value: object) -> None:
    """Store an info entry as an HDF5 attribute where it has a faithful form."""
    if value is None:
        attrs[key] = "none"
    elif isinstance(value, bool | np.bool_):
        attrs[key] = bool(value)
    elif isinstance(value, int | float | str | np.integer | np.floating):
        attrs[key] = value
    elif isinstance(value, list | tuple | np.ndarray):
        arr = np.asarray(value)
        if arr.dtype.kind in "biuf":
            attrs[key] = arr
        else:
            attrs[key] = np.array([str(v) for v in arr.reshape(-1)], dtype=h5py.string_dtype())
    else:
        attrs[key] = str(value)


def _write_motion(group: h5py.Group, scene: Scene) -> None:
    """The prescribed motion's parameters (or table), with units."""
    motion = scene.motion
    units = scene.model.units
    group.attrs["type"] = scene.motion_type
    if scene.is_free:
        from .free_scene import write_free_motion

        write_free_motion(group, motion, units)
    elif isinstance(motion, SpinUp):
        group.attrs["axis"] = motion.axis
        group.attrs["final_rate"] = motion.final_rate
        group.attrs["rise_time"] = motion.rise_time
    elif isinstance(motion, ConstantRates):
        group.attrs["velocity"] = motion.velocity
        group.attrs["angular_velocity"] = motion.angular_velocity
    elif isinstance(motion, TabulatedMotion):
        if scene.motion_file is not None:
            group.attrs["file"] = str(scene.motion_file)
        group.create_dataset("t", data=motion.time).attrs["units"] = units.time
        group.create_dataset("velocity", data=motion.velocity).attrs["units"] = (
            f"{units.length}/{units.time}"
        )
        group.create_dataset("angular_velocity", data=motion.angular_velocity).attrs["units"] = (
            f"rad/{units.time}"
        )


def _write_h5(path: Path, run: SceneRun) -> None:
    scene = run.scene
    units = scene.model.units
    length, time, force = units.length, units.time, units.force
    with h5py.File(path, "w") as f:
        f.attrs["format"] = RESULTS_FORMAT_NAME
        f.attrs["format_version"] = RESULTS_FORMAT_VERSION
        f.attrs["scene_name"] = scene.name
        f.attrs["scene_file"] = str(scene.path)
        f.attrs["model_path"] = str(scene.model_path)
        f.attrs["primary_theory"] = scene.primary_theory
        f.attrs["theories"] = np.array(list(run.runs), dtype=h5py.string_dtype())
        f.attrs["n_modes"] = scene.n_modes
        f.attrs["n_modes_available"] = scene.n_modes_available
        f.attrs["motion_type"] = scene.motion_type
        f.attrs["duration"] = scene.duration
        f.attrs["damping_ratio"] = scene.damping_ratio
        f.attrs["unit_system"] = units.system
        for quantity in ("length", "mass", "time", "force"):
            f.attrs[f"unit_{quantity}"] = getattr(units, quantity)
        f.attrs["scene_toml"] = scene.source
        f.create_dataset("/modes/omega", data=scene.model.omega).attrs["units"] = f"rad/{time}"
        _write_motion(f.create_group("motion"), scene)
        if scene.bodies is not None:
            _write_bodies(f, scene)
        if run.verdicts is not None:
            write_verdicts(f.create_group("verdicts"), run.verdicts)

        points = f.create_group("points")
        points.create_dataset(
            "name", data=np.array([p.name for p in scene.points], dtype=h5py.string_dtype())
        )
        points.create_dataset(
            "node_index", data=np.array([p.node_index for p in scene.points], dtype=np.int64)
        )
        for key, attr in (
            ("requested_position", "requested_position"),
            ("node_position", "node_position"),
        ):
            data = np.array([getattr(p, attr) for p in scene.points], dtype=float).reshape(-1, 3)
            points.create_dataset(key, data=data).attrs["units"] = length
        points.create_dataset(
            "has_second_order",
            data=second_order_rows(
                scene.model, np.array([p.node_index for p in scene.points], dtype=int)
            )
            >= 0,
        )
        points.create_dataset(
            "distance", data=np.array([p.distance for p in scene.points], dtype=float)
        ).attrs["units"] = length

        for theory, theory_run in run.runs.items():
            res = theory_run.result
            g = f.create_group(theory)
            g.attrs["motion_stiffness"] = theory == THEORY_PRESENT
            g.attrs["method"] = scene.integrator.method
            dt = res.info.get("dt", scene.integrator.dt)
            g.attrs["dt"] = "adaptive" if dt is None else float(dt)
            g.attrs["node_index"] = np.array([p.node_index for p in scene.points], dtype=np.int64)
            info = g.create_group("info")
            for key, value in res.info.items():
                _set_attr(info.attrs, str(key), value)
            g.create_dataset("t", data=res.t).attrs["units"] = time
            g.create_dataset("q", data=res.q).attrs["units"] = f"sqrt({units.mass})*{length}"
            g.create_dataset("qdot", data=res.qdot).attrs["units"] = (
                f"sqrt({units.mass})*{length}/{time}"
            )
            disp = g.create_dataset("point_displacement", data=theory_run.point_displacement)
            disp.attrs["units"] = length
            disp.attrs["frame"] = _points_frame(scene)
            disp.attrs["points"] = np.array(
                [p.name for p in scene.points], dtype=h5py.string_dtype()
            )
            disp.attrs["second_order"] = theory_run.second_order_displacement is not None
            if theory_run.second_order_displacement is not None:
                second = g.create_dataset(
                    "point_displacement_second_order", data=theory_run.second_order_displacement
                )
                second.attrs["units"] = length
                second.attrs["frame"] = _points_frame(scene)
            _write_stress(g, theory_run.stress, units)
            _write_body_stress(g, theory_run.body_stress, units)
            g.create_dataset("hub_force", data=res.hub_force).attrs["units"] = force
            g.create_dataset("hub_torque", data=res.hub_torque).attrs["units"] = f"{force}*{length}"
            energy = g.create_group("energy")
            for key, values in res.energy.items():
                energy.create_dataset(str(key), data=np.asarray(values, dtype=float)).attrs[
                    "units"
                ] = f"{force}*{length}"
            for key in ("speeds", "attitude", "position"):
                value = getattr(res, key, None)
                if value is not None:
                    g.create_dataset(key, data=np.asarray(value, dtype=float))
            if scene.is_free:
                from .free_scene import write_free_group

                write_free_group(g, scene.motion, res, units, scene.free.model.mass)


def _write_stress(group: h5py.Group, stresses, units) -> None:
    """``<theory>/stress/<kind>``: components, measure and its residual part, per point."""
    if not stresses:
        return
    root = group.create_group("stress")
    for entry in stresses:
        g = root.create_group(entry.kind)
        names = np.array(list(entry.points), dtype=h5py.string_dtype())
        g.attrs["points"] = names
        g.attrs["components"] = np.array(list(entry.components), dtype=h5py.string_dtype())
        g.attrs["measure"] = entry.measure_name
        g.attrs["unavailable_sets"] = np.array(
            list(entry.unavailable_sets), dtype=h5py.string_dtype()
        )
        g.create_dataset("node_index", data=entry.node_indices)
        values = g.create_dataset("values", data=entry.values)
        values.attrs["units"] = (
            units.stress
            if entry.kind == "solid"
            else f"{units.force} (N, Q2, Q3), {units.force}*{units.length} (T, M2, M3)"
        )
        values.attrs["axes"] = "B" if entry.kind == "solid" else "element x, y, z"
        g.create_dataset("measure", data=entry.measure).attrs["units"] = units.stress
        g.create_dataset("residual_measure", data=entry.residual_measure).attrs["units"] = (
            units.stress
        )
        g.create_dataset("yield_strength", data=entry.yield_strength).attrs["units"] = units.stress


def _write_body_stress(group: h5py.Group, peak: BodyStressPeak | None, units) -> None:
    """``<theory>/stress/body``: the whole body's element-averaged von Mises peak."""
    if peak is None:
        return
    g = group.require_group("stress").create_group("body")
    g.attrs["peak"] = peak.value
    g.attrs["cell"] = peak.cell
    g.attrs["centroid"] = peak.centroid
    g.attrs["time_index"] = peak.time_index
    g.attrs["units"] = units.stress
    g.create_dataset("max_history", data=peak.max_history).attrs["units"] = units.stress
    g.create_dataset("cell_peak", data=peak.cell_peak, compression="gzip").attrs["units"] = (
        units.stress
    )


def write_results(
    outdir: str | os.PathLike, run: SceneRun, *, paraview_frames: int | None = None
) -> dict[str, Path]:
    """Write ``results.h5`` and the results CSV files into ``outdir``.

    Files (all replaced atomically, only after every one has been written):

    - ``results.h5``: every theory run (layout in ``docs/scene-format.md``);
    - ``results.csv``: ``t`` and the point displacements of the primary theory;
    - with ``compare = true`` also ``results_present.csv`` (motion stiffness on)
      and ``results_conventional.csv`` (off); ``results.csv`` equals the one of
      the primary theory;
    - with ``paraview_frames``: ``body.xdmf`` + ``body.h5``, the deformed body of
      every theory in its rigid motion (:mod:`flexbody.dynamics.interop.paraview`).

    Returns
    -------
    dict of str to Path
        File name -> path written.
    """
    scene = run.scene
    with AtomicFileSet(outdir) as files:
        _write_h5(files.temporary("results.h5"), run)
        primary = files.temporary("results.csv")
        if scene.compare:
            written = {}
            for theory in (THEORY_PRESENT, THEORY_CONVENTIONAL):
                written[theory] = files.temporary(f"results_{theory}.csv")
                _write_csv(written[theory], scene, run.runs[theory])
            # results.csv is the primary theory's file: its bytes, not formatted again
            shutil.copyfile(written[scene.primary_theory], primary)
        else:
            _write_csv(primary, scene, run.primary)
        if paraview_frames is not None:
            from .interop.paraview import write_scene_paraview

            write_scene_paraview(
                files.temporary("body.xdmf"),
                files.temporary("body.h5"),
                run,
                n_frames=paraview_frames,
                final_h5_name="body.h5",
            )
    return dict(files.written)
