"""Plain-text summaries of a model file and of a scene run (used by the CLI).

The functions only format; they compute nothing the library does not already
hold, except the symmetry check of the motion-stiffness matrices.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from flexbody.core.model import (
    LOAD_SET_NAMES,
    SYMMETRY_TOLERANCE,
    FlexibleBodyModel,
    motion_stiffness_asymmetry,
)

from .interop.mbdyn_modes import fem_label
from .rounding import format_position

if TYPE_CHECKING:  # the engine is not needed to describe a model file
    from .results import SceneRun

__all__ = [
    "SYMMETRY_TOLERANCE",
    "motion_stiffness_asymmetry",
    "frequency_clusters",
    "format_build_record",
    "format_model_summary",
    "format_run_summary",
]


def frequency_clusters(model: FlexibleBodyModel, cluster_tol: float = 1e-3) -> list[list[int]]:
    """Groups (0-based mode indices) of adjacent modes with near-equal frequencies.

    Two neighbours belong to one cluster when ``|ω_{i+1} − ω_i| ≤ tol·ω_{i+1}``,
    the rule :meth:`FlexibleBodyModel.truncated` applies.  Singletons omitted.
    """
    clusters: list[list[int]] = []
    w = model.omega
    for i in range(model.n_modes - 1):
        if abs(w[i + 1] - w[i]) <= cluster_tol * max(abs(w[i + 1]), 1e-300):
            if clusters and clusters[-1][-1] == i:
                clusters[-1].append(i + 1)
            else:
                clusters.append([i, i + 1])
    return clusters


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in np.asarray(v).reshape(-1)) + ")"


def format_model_summary(model: FlexibleBodyModel, path: str | Path) -> str:
    """Text description of a model: units, inertia, frequencies, load sets, S symmetry."""
    u = model.units
    lines = [
        f"model file: {path}",
        f"units: {u.system} (length {u.length}, mass {u.mass}, time {u.time}, force {u.force})",
        f"nodes: {model.n_nodes}",
        f"modes: {model.n_modes}",
        f"mass m = {model.mass:.6g} {u.mass}",
        f"first moment c = {_vec(model.first_moment)} {u.mass}·{u.length}",
        f"centre of mass c/m = {_vec(model.first_moment / model.mass)} {u.length}",
        f"inertia about O, J [{u.mass}·{u.length}^2] =",
    ]
    lines += ["    " + "  ".join(f"{x:14.6g}" for x in row) for row in model.inertia]
    clusters = frequency_clusters(model)
    in_cluster = {i: k for k, group in enumerate(clusters, start=1) for i in group}
    lines += [
        "",
        f"  {'mode':>4}  {'omega [rad/' + u.time + ']':>18}  {'f [' + u.frequency + ']':>14}  note",
    ]
    for i, w in enumerate(model.omega):
        note = f"repeated-frequency cluster {in_cluster[i]}" if i in in_cluster else ""
        lines.append(f"  {i + 1:>4}  {w:>18.8g}  {w / (2.0 * math.pi):>14.8g}  {note}")
    allowed = [
        n for n in range(1, model.n_modes + 1) if not any(n - 1 in g and n in g for g in clusters)
    ]
    lines.append(f"n_modes values that keep clusters whole: {', '.join(map(str, allowed))}")
    if u.time != "s":
        lines.append(f"(f in cycles per {u.time})")

    asym = motion_stiffness_asymmetry(model.motion_stiffness)
    lines += ["", "load sets (motion stiffness S^(k), Eq. 38):"]
    lines.append(f"  {'k':>2}  {'name':<10}  {'max|S|':>12}  {'asymmetry':>10}  status")
    for k, (name, status) in enumerate(zip(LOAD_SET_NAMES, model.load_set_status, strict=True)):
        scale = float(np.max(np.abs(model.motion_stiffness[k])))
        lines.append(f"  {k + 1:>2}  {name:<10}  {scale:>12.4g}  {asym[k]:>10.2e}  {status}")
    n_computed = int(np.sum(model.load_sets_computed))
    bad = [k + 1 for k in range(len(asym)) if asym[k] > SYMMETRY_TOLERANCE]
    lines.append(f"computed: {n_computed} of {len(LOAD_SET_NAMES)} load sets")
    if bad:
        lines.append(
            f"S symmetry check FAILED (relative asymmetry > {SYMMETRY_TOLERANCE:g}) for k = "
            + ", ".join(map(str, bad))
        )
    else:
        lines.append(
            f"S symmetry check passed: all 21 S^(k) symmetric to {SYMMETRY_TOLERANCE:g} relative "
            f"(largest {float(np.max(asym)):.2e})"
        )
    nodes = model.second_order_nodes
    lines += ["", f"second-order (foreshortening) matrices: {nodes.size} output node(s)"]
    lines += [f"  node {n} at {_vec(model.nodes[n])} {u.length}" for n in nodes]
    if nodes.size == 0:
        lines.append(
            "  (none: point outputs are the linear modal sum; build with --output-points SCENE)"
        )
    lines += _stress_shape_lines(model)
    lines += ["", *format_build_record(model.build, u.time), "", "metadata:"]
    if model.metadata:
        lines += [f"  {key}: {value}" for key, value in sorted(model.metadata.items())]
    else:
        lines.append("  (none)")
    return "\n".join(lines)


def _model_lines(scene) -> list[str]:
    """``model: PATH``, or with ``[[bodies]]`` one line per body: its model, modes kept,
    frame on the hub and points (their displacements are in the body's own frame)."""
    if scene.bodies is None:
        return [f"model: {scene.model_path}"]
    layout = scene.bodies
    lines = [f"bodies: {len(layout.names)} on one hub (points in each body's own frame)"]
    for i, body in enumerate(scene.file.bodies):
        omega = scene.model.omega[layout.mode_indices[i]]
        points = [p.name for p in scene.points if layout.body_of_node(p.node_index) == i]
        lines.append(
            f"  {body.name}: {body.model_path}, {omega.size} modes "
            f"(omega {omega.min():.6g} .. {omega.max():.6g}), at {_vec(body.position)} with "
            f"b1 {_vec(body.axes[:, 0])}, b2 {_vec(body.axes[:, 1])}; points "
            f"{', '.join(points) or 'none'}"
        )
    return lines


def format_run_summary(run: SceneRun, files: Mapping[str, Path]) -> str:
    """Text summary of a scene run and the files written."""
    scene = run.scene
    u = scene.model.units
    s = scene.integrator
    lines = [
        f"scene: {scene.name} ({scene.path})",
        *_model_lines(scene),
        f"modes used: {scene.n_modes} of {scene.n_modes_available} "
        f"(omega {scene.model.omega[0]:.6g} .. {scene.model.omega[-1]:.6g} rad/{u.time})",
        f"motion: {scene.motion.describe() if scene.is_free else scene.motion_type}, "
        f"duration {scene.duration:g} {u.time}",
        f"theories: {', '.join(run.runs)} (primary: {scene.primary_theory})",
    ]
    if scene.points:
        lines.append("output points (nearest node):")
        size = float(np.ptp(scene.model.nodes, axis=0).max()) or 1.0  # the body's scale
        for p in scene.points:
            lines.append(
                f"  {p.name}: requested {_vec(p.requested_position)} -> node {p.node_index} "
                f"(FEM label {fem_label(p.node_index)} in an MBDyn export) at "
                f"{format_position(p.node_position, size)} {u.length}, distance "
                f"{p.distance:.4g} {u.length}"
            )
    else:
        lines.append("output points: none")
    # only the settings the method reads: generalized-α its step and ρ∞ (rtol and atol
    # are not used by a fixed-step scheme), the adaptive and implicit-midpoint methods
    # their tolerances
    if s.method == "generalized-alpha" and not scene.is_free:
        used = f"rho_inf {s.rho_inf:g}"
    else:
        used = f"rtol {s.rtol:g}, atol {s.atol:g}"
    lines.append(f"method: {s.method} (dt {scene.time_step.dt:.4g} {u.time}, {used})")
    lines.append(f"time step: {scene.time_step.reason}")
    for theory, theory_run in run.runs.items():
        info = theory_run.result.info
        steps = info.get("n_steps", "?")
        wall = info.get("wall_time_s")
        wall_text = "?" if wall is None else f"{float(wall):.3g} s"
        lines.append(f"{theory}: {steps} steps, wall time {wall_text}")
        left = _diverged_at(run.verdicts, theory)
        if left is not None:  # its peaks are the divergence's, not the body's response
            lines.append(
                f"  diverged (left the body's scale at t = {left:.6g} {u.time}): its peaks "
                "below are the divergence's size, not a displacement or stress of the body"
            )
        peaks = theory_run.peak_displacement
        for p, peak in zip(scene.points, peaks, strict=True):
            lines.append(f"  peak |u| at {p.name}: {peak:.6g} {u.length}")
        lines += _stress_peak_lines(theory_run, u)
        if getattr(scene, "free", None) is not None:
            from .free_scene import drift_lines

            lines += drift_lines(scene, theory, theory_run.result)
    if run.verdicts is not None:
        from .validity import format_verdicts

        lines += format_verdicts(run.verdicts, u.length)
    lines.append("files written:")
    lines += [f"  {path}" for path in files.values()]
    return "\n".join(lines)


def _stress_shape_lines(model: FlexibleBodyModel) -> list[str]:
    """What the model's ``/stress`` group holds (docs/stress.md)."""
    lines = []
    if model.stress_field is not None:
        f = model.stress_field
        lines.append(
            f"whole-body stress shapes: {f.n_cells} cells (element averages, float32, "
            f"{f.nbytes / 2**20:.2f} MiB)"
        )
    if not model.stress:
        return lines + ["stress shapes: none at output points (build with --output-points SCENE)"]
    for g in model.stress:
        if g.kind == "none":
            lines.append(f"stress shapes: {g.nodes.size} output node(s) without stress: {g.reason}")
            continue
        strength = g.yield_strength[np.isfinite(g.yield_strength)]
        given = (
            f", yield strength {strength.min():.4g}–{strength.max():.4g} {model.units.stress}"
            if strength.size
            else ", no yield strength"
        )
        missing = [LOAD_SET_NAMES[k] for k in np.flatnonzero(~g.static_available)]
        lines.append(
            f"stress shapes ({g.kind}): {g.nodes.size} output node(s), components "
            f"{', '.join(g.components)}{given}"
            + (f"; no static stress for {', '.join(missing)}" if missing else "")
        )
    return lines


def _diverged_at(verdicts, theory: str) -> float | None:
    """When ``theory``'s response left the body's scale, from its divergence verdict."""
    from .validity import STATUS_DIVERGED

    for check in () if verdicts is None else verdicts.checks:
        if check.name == "divergence" and check.theory == theory:
            if check.status == STATUS_DIVERGED:
                return float(check.values.get("left_scale_time", float("nan")))
    return None


def _stress_peak_lines(theory_run, units) -> list[str]:
    """The largest von Mises (solids) and fibre stress (beams) at the output points:
    value, where, when."""
    lines = []
    t = theory_run.result.t
    for entry in getattr(theory_run, "stress", ()):
        value, j, i = entry.peak()
        words = {
            "solid": "von Mises stress",
            "shell": "von Mises stress (shell surfaces)",
        }.get(entry.kind, "fibre stress")
        no_fibres = [
            entry.points[k]
            for k in range(len(entry.points))
            if entry.kind == "beam"
            and np.isnan(entry.measure[:, k]).all()
            and np.isfinite(entry.values[:, k]).all()
        ]
        if no_fibres:
            lines.append(
                f"  fibre stress not formed at {', '.join(no_fibres)}: the beam section gives "
                "no extreme fibres (cy, cz in the spec's section; C–F points on a PBAR/PBEAM); "
                "the resultants N … M3 are written"
            )
        if j < 0:
            if not no_fibres:
                lines.append(f"  largest {words} at the output points: not finite")
            continue
        lines.append(
            f"  largest {words} at the output points: {value:.4g} {units.stress} at "
            f"{entry.points[j]} (node {int(entry.node_indices[j])}) at t = {t[i]:.6g} {units.time}"
        )
    body = getattr(theory_run, "body_stress", None)
    if body is not None:
        if body.cell < 0:
            lines.append("  largest von Mises stress over the whole body: not finite")
        else:
            where = "(" + ", ".join(f"{x:.4g}" for x in body.centroid) + ")"
            lines.append(
                f"  largest von Mises stress over the whole body (cell averages): "
                f"{body.value:.4g} {units.stress} in cell {body.cell} at {where} {units.length} "
                f"at t = {t[body.time_index]:.6g} {units.time}"
            )
    return lines


def format_build_record(record, time_unit: str = "s") -> list[str]:
    """Lines saying how a model was built (its ``/build`` record, schema 2)."""
    if not record.recorded:
        lines = [
            "build record: none (a schema-1 file): no input digests, so `flexbody run` judges "
            "its staleness by file times; rebuild to record them"
        ]
    else:
        lines = [f"build record: fidelity {record.fidelity}, {_versions(record.versions)}"]
        if record.spec_path:
            lines.append(f"  spec {record.spec_path} (sha256 {record.spec_hash[:12]}…)")
        lines += [f"  read {f.path} (sha256 {f.sha256[:12]}…)" for f in record.input_files]
        if record.output_points.size:
            lines.append(f"  built for {len(record.output_points)} output point(s)")
    for reason in record.fidelity_reasons:
        lines.append(f"  auto: {reason}")
    if math.isfinite(record.time_step):
        lines.append(
            f"  time step {record.time_step:.4g} {time_unit}"
            + (f": {record.time_step_reason}" if record.time_step_reason else "")
        )
    sets = ", ".join(record.static_correction_sets) or "none"
    lines.append(f"  static correction: {sets}")
    if record.truncation_errors:
        listing = ", ".join(f"{k} {v:.2%}" for k, v in record.truncation_errors.items())
        lines.append(f"  truncation errors of the static responses: {listing}")
    return lines


def _versions(versions) -> str:
    if not versions:
        return "versions not recorded"
    return ", ".join(f"{k} {v}" for k, v in versions.items())
