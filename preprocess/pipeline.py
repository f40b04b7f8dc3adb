"""The preprocess pipeline: mesh → modes → loads → geometric stiffness → invariants → export.

:func:`build_model` composes the stage modules; it is what ``python -m preprocess``
runs.  One factorization of K serves the eigen-solve and all static solves.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dynamics.model import LOAD_SET_NAMES, FlexibleBodyModel

from . import (
    fem,
    forms,
    geometric_stiffness,
    invariants,
    loads,
    mesh,
    modes,
    second_order,
    static_correction,
    truncation,
)
from .export import assemble_model, export_model
from .progress import StageTimer
from .solver import matrix_times_columns
from .spec import PreprocessSpec

__all__ = ["PipelineReport", "build_model", "modal_analysis", "solid_eigenproblem"]


@dataclass
class PipelineReport:
    """What a preprocess run did.

    Attributes
    ----------
    model : FlexibleBodyModel
    output : Path or None
    timings : dict of str to float
        Wall time per stage [s].
    n_dofs : int
        Displacement DOFs (3 × nodes).
    n_cells : int
    checks : dict of str to float
        Self-checks (orthonormality error, S asymmetry, ...).
    truncation_errors : dict of str to float
        Relative energy-norm error of the modal representation of each solved
        load set's static response (:mod:`preprocess.truncation`).
    """

    model: FlexibleBodyModel
    output: Path | None
    timings: dict[str, float]
    n_dofs: int
    n_cells: int
    checks: dict[str, float] = field(default_factory=dict)
    truncation_errors: dict[str, float] = field(default_factory=dict)


def build_model(
    spec: PreprocessSpec,
    output: str | Path | None = None,
    *,
    quiet: bool = False,
    geometric_stiffness_method: str = "quadrature",
    load_sets=None,
    load_set_reason: str = "not needed by the scene",
    static_correction_tolerance: float | None = None,
    body=None,
    output_points=None,
) -> PipelineReport:
    """Run the whole pipeline for a solid body and (optionally) write the model file.

    Parameters
    ----------
    spec : PreprocessSpec
    output : path, optional
        Model file to write (atomically). Nothing is written when None.
    quiet : bool
        Suppress the progress display.
    geometric_stiffness_method : {"quadrature", "assembly"}
        Project Eq. 22 on the modes at the quadrature points (fast, default) or by
        assembling each K_G⁽ᵏ⁾ (reference).
    load_sets : (21,) bool array, optional
        Only these unit load sets get static solves and S⁽ᵏ⁾ (pruning from a
        scene, :func:`dynamics.pruning.active_load_sets`); the others are flagged
        ``"pruned (<load_set_reason>)"``.  Default: all 12 force sets.
    static_correction_tolerance : float, optional
        Also add the static response of every computed force set whose
        energy-norm truncation error on the vibration modes exceeds this
        (:mod:`preprocess.truncation`) — static correction chosen by the model.
    body : preprocess.mesh.MeshedBody, optional
        The mesh of ``spec.mesh`` already made (by a mesh study); not meshed again.
    output_points : (p, 3) array, optional
        Output point positions (a scene's ``[[output.points]]``; added to the
        spec's ``[output] points``): each is snapped to its nearest node and gets
        second-order (foreshortening) matrices (:mod:`preprocess.second_order`;
        3 more static solves per point).
    """
    from mpi4py import MPI

    if MPI.COMM_WORLD.size > 1:
        from dynamics.errors import InputError

        raise InputError(
            f"preprocess runs on one MPI rank for now (this run has {MPI.COMM_WORLD.size}); "
            "the invariants and static-correction stages gather dense arrays serially. "
            "Run it without mpirun"
        )
    from .structural.pipeline import build_structural_model, uses_structural_families

    if uses_structural_families(spec):
        report = build_structural_model(spec, output=None, quiet=quiet, output_points=output_points)
        if load_sets is not None:
            report.model = _prune_statuses(report.model, load_sets, load_set_reason)
        if output is not None:
            report.output = export_model(output, report.model)
        return report
    project = {
        "quadrature": geometric_stiffness.modal_geometric_stiffness,
        "assembly": geometric_stiffness.modal_geometric_stiffness_by_assembly,
    }[geometric_stiffness_method]
    timer = StageTimer(quiet=quiet)
    t0 = time.perf_counter()
    with timer.stage("mesh"):
        if body is None:
            body = mesh.mesh_body(spec.mesh, spec.clamp, progress=not quiet)
        disc = fem.discretize_solid(body, spec.materials, spec.clamp.group, spec.mesh.order)
    n_nodes = disc.n_nodes
    n_cells = body.mesh.topology.index_map(3).size_local
    with timer.stage("assemble K, M"):
        stiffness, mass, m_form = _stiffness_and_mass(disc)
        mass_unconstrained = fem.assemble(m_form)
        import ufl

        us, vs = ufl.TrialFunction(disc.scalar_space), ufl.TestFunction(disc.scalar_space)
        scalar_mass = invariants.petsc_to_scipy(
            fem.assemble(fem.compile_form(forms.mass_form(us, vs, disc.density, disc.dx)))
        )
    fields = loads.unit_kinematic_fields(disc.node_coordinates)
    with timer.stage("modes (SLEPc)"):
        load_vectors = loads.unit_load_vectors(mass_unconstrained, fields, disc.clamped_nodes)
        momentum_rows = -load_vectors[:, :3].T  # X_aᵀ M (clamp rows zero; φ is zero there)
        basis = modes.compute_modes(stiffness, mass, spec.modes, momentum_rows)
    nu = basis.omega.size
    wanted = np.ones(12, dtype=bool) if load_sets is None else np.asarray(load_sets)[:12].copy()
    needed = wanted.copy()
    needed[list(spec.modes.static_correction)] = True  # static correction needs its responses
    solve_sets = np.nonzero(needed)[0]
    with timer.stage(f"static solves ({solve_sets.size} sets)"):
        static = np.zeros_like(load_vectors)
        static[:, solve_sets] = loads.solve_unit_loads(
            basis.static_solver,
            load_vectors[:, solve_sets],
            lambda i, n: timer.item("static solves", i, n),
        )
    correction_modes: list[int] = []
    correction_sets = set(spec.modes.static_correction)
    if static_correction_tolerance is not None:
        kept_sets = np.nonzero(wanted)[0]
        errs = truncation.static_truncation_errors(
            stiffness, mass, basis.vectors, static[:, kept_sets]
        )
        correction_sets |= {
            int(k) for k, e in zip(kept_sets, errs, strict=True) if e > static_correction_tolerance
        }
    if correction_sets:
        with timer.stage("static correction"):
            sets = sorted(correction_sets)
            omega_aug, vectors_aug, flags = static_correction.augment_with_static_responses(
                stiffness, mass, basis.vectors, basis.omega, static[:, sets]
            )
            basis = modes.ModalBasis(omega_aug, vectors_aug, basis.static_solver, basis.n_converged)
            correction_modes = [int(i) + 1 for i in np.nonzero(flags)[0]]
        nu = basis.omega.size
    with timer.stage("geometric stiffness"):
        kept = np.nonzero(wanted)[0]
        stiffness_sets = np.zeros((12, nu, nu))
        if kept.size:
            stiffness_sets[kept] = project(
                disc,
                static[:, kept],
                basis.vectors,
                lambda i, n: timer.item("geometric stiffness", i, n),
            )
    with timer.stage("second-order points"):
        point_nodes, point_matrices = second_order.second_order_point_matrices(
            disc.node_coordinates,
            (spec.output_points, output_points),
            dofs_per_node=3,
            n_modes=nu,
            solve=lambda f: loads.solve_unit_loads(basis.static_solver, f),
            project=lambda d: project(disc, d, basis.vectors),
            constrained_dofs=(3 * disc.clamped_nodes[:, None] + np.arange(3)).reshape(-1),
        )
    errors = truncation.static_truncation_errors(
        stiffness, mass, basis.vectors, static[:, solve_sets]
    )
    truncation_errors = {
        LOAD_SET_NAMES[k]: float(e) for k, e in zip(solve_sets, errors, strict=True)
    }
    with timer.stage("invariants"):
        shapes = basis.vectors.reshape(n_nodes, 3, nu)
        inv = invariants.body_invariants(scalar_mass, disc.node_coordinates, shapes)
        modal_forcing = basis.vectors.T @ load_vectors  # Φᵀ f⁽ᵏ⁾, (ν, 12)
        gram = basis.vectors.T @ matrix_times_columns(mass, basis.vectors)
    checks = {
        "orthonormality_error": float(np.abs(gram - np.eye(nu)).max()),
    }
    metadata = {
        "name": spec.name,
        "source": str(spec.mesh.source),
        "element": f"{spec.mesh.element} P{spec.mesh.order}",
        "n_cells": int(n_cells),
        "n_dofs": int(3 * n_nodes),
        "materials": "; ".join(
            f"{g}: E={m.youngs_modulus:g} nu={m.poisson_ratio:g} rho={m.density:g}"
            for g, m in spec.materials.items()
        ),
        "preprocess_wall_time_s": 0.0,
        "static_correction_modes": ",".join(map(str, correction_modes)),
        "static_correction_sets": ",".join(LOAD_SET_NAMES[k] for k in sorted(correction_sets)),
        "n_vibration_modes": int(nu - len(correction_modes)),
    }
    model = assemble_model(
        node_coordinates=disc.node_coordinates,
        omega=basis.omega,
        mode_shapes=shapes,
        invariants=inv,
        force_set_stiffness=stiffness_sets,
        force_set_modal_forcing=modal_forcing,
        units=spec.units,
        metadata=metadata,
        force_sets_computed=wanted,
        pruned_reason=load_set_reason,
    )
    model = dataclasses.replace(
        model,
        second_order_nodes=point_nodes,
        second_order_matrices=point_matrices,
        mesh_attributes=mesh.mesh_attributes(body, spec.materials),
    )
    for name, err in truncation_errors.items():
        model.metadata[f"truncation_error_{name}"] = err
    for name, seconds in timer.timings.items():
        model.metadata[f"time_{name.split(' ')[0].replace(',', '')}_s"] = round(seconds, 4)
    out_path = None
    if output is not None:
        with timer.stage("write model"):
            model.metadata["preprocess_wall_time_s"] = round(time.perf_counter() - t0, 3)
            out_path = export_model(output, model)
    return PipelineReport(
        model, out_path, dict(timer.timings), 3 * n_nodes, n_cells, checks, truncation_errors
    )


def _stiffness_and_mass(disc):
    """Constrained K (unit diagonal at the clamp), M (zero there) and the compiled mass form."""
    k_form = fem.compile_form(
        forms.stiffness_form(disc.trial, disc.test, disc.lmbda, disc.mu, disc.dx)
    )
    m_form = fem.compile_form(forms.mass_form(disc.trial, disc.test, disc.density, disc.dx))
    stiffness = fem.assemble(k_form, [disc.clamp_bc], diagonal=1.0)
    mass = fem.assemble(m_form, [disc.clamp_bc], diagonal=0.0)
    return stiffness, mass, m_form


def solid_eigenproblem(spec: PreprocessSpec, body):
    """K, M and (zero) momentum rows of a meshed solid body, for frequency-only solves.

    Returns
    -------
    (stiffness, mass, rows)
        PETSc matrices and a (3, n_dofs) array of zeros (no mode orientation wanted).
    """
    disc = fem.discretize_solid(body, spec.materials, spec.clamp.group, spec.mesh.order)
    stiffness, mass, _ = _stiffness_and_mass(disc)
    return stiffness, mass, np.zeros((3, 3 * disc.n_nodes))


def modal_analysis(
    spec: PreprocessSpec, n_modes: int, *, max_frequency: float | None = None
) -> np.ndarray:
    """Natural frequencies only (mesh, K, M, eigen-solve) [rad/time], ascending.

    Parameters
    ----------
    n_modes : int
        How many (at least; clusters are kept whole).
    max_frequency : float, optional
        Instead, all modes below this ω [rad/time] (at least one; ``n_modes``
        is then the starting guess of the solver).
    """
    import dataclasses

    from .spec import ModesSpec

    if max_frequency is not None:
        modes_spec = ModesSpec(count=None, max_frequency_hz=max(max_frequency, 0) / (2 * np.pi))
    else:
        modes_spec = ModesSpec(count=n_modes)
    spec = dataclasses.replace(spec, modes=modes_spec)
    from .structural.pipeline import build_structural_model, uses_structural_families

    if uses_structural_families(spec):
        return build_structural_model(spec, quiet=True).model.omega
    stiffness, mass, rows = solid_eigenproblem(spec, mesh.mesh_body(spec.mesh, spec.clamp))
    try:
        basis = modes.compute_modes(stiffness, mass, modes_spec, rows)
    except Exception:
        if max_frequency is None:
            raise
        basis = modes.compute_modes(stiffness, mass, ModesSpec(count=1), rows)
    return basis.omega


def _prune_statuses(model: FlexibleBodyModel, load_sets, reason: str) -> FlexibleBodyModel:
    """Flag (and zero) the computed sets outside ``load_sets`` as pruned."""
    import dataclasses

    mask = np.asarray(load_sets, dtype=bool)
    status = list(model.load_set_status)
    s = model.motion_stiffness.copy()
    for k in range(len(status)):
        if not mask[k] and status[k] == "computed":
            status[k] = f"pruned ({reason})"
            s[k] = 0.0
    return dataclasses.replace(model, motion_stiffness=s, load_set_status=tuple(status))
