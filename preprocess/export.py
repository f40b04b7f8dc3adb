"""Export stage: assemble the FlexibleBodyModel and write it with dynamics' schema module."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dynamics.model import (
    N_LOAD_SETS,
    STATUS_COMPUTED,
    STATUS_NO_ROTARY,
    FlexibleBodyModel,
    Units,
    write_model,
)

from .invariants import BodyInvariants

__all__ = ["assemble_model", "export_model"]


def assemble_model(
    *,
    node_coordinates: np.ndarray,
    omega: np.ndarray,
    mode_shapes: np.ndarray,
    invariants: BodyInvariants,
    force_set_stiffness: np.ndarray,
    force_set_modal_forcing: np.ndarray,
    units: str,
    metadata: dict,
    force_sets_computed: np.ndarray | None = None,
    pruned_reason: str = "not needed by the scene",
) -> FlexibleBodyModel:
    """The model of a solid body: 12 force sets computed, 9 couple sets flagged.

    Parameters
    ----------
    node_coordinates : (n, 3)
    omega : (ν,)
    mode_shapes : (n, 3, ν)
    force_set_stiffness : (12, ν, ν)
    force_set_modal_forcing : (ν, 12)
    force_sets_computed : (12,) bool, optional
        Which force sets hold computed S⁽ᵏ⁾; the others are flagged pruned.
    """
    nu = omega.size
    motion_stiffness = np.zeros((N_LOAD_SETS, nu, nu))
    motion_stiffness[:12] = force_set_stiffness
    modal_forcing = np.zeros((nu, N_LOAD_SETS))
    modal_forcing[:, :12] = force_set_modal_forcing
    computed = np.ones(12, bool) if force_sets_computed is None else force_sets_computed
    status = (
        tuple(STATUS_COMPUTED if c else f"pruned ({pruned_reason})" for c in computed)
        + (STATUS_NO_ROTARY,) * 9
    )
    return FlexibleBodyModel(
        nodes=node_coordinates,
        omega=omega,
        phi=mode_shapes,
        psi=np.zeros_like(mode_shapes),
        mass=invariants.mass,
        first_moment=invariants.first_moment,
        inertia=invariants.inertia,
        modal_momentum=invariants.modal_momentum,
        modal_angular_momentum=invariants.modal_angular_momentum,
        modal_first_moment=invariants.modal_first_moment,
        modal_second_moment=invariants.modal_second_moment,
        modal_cross_moment=invariants.modal_cross_moment,
        motion_stiffness=motion_stiffness,
        load_set_status=status,
        modal_forcing=modal_forcing,
        units=Units(units),
        metadata=metadata,
    )


def export_model(path: str | Path, model: FlexibleBodyModel) -> Path:
    """Write atomically through :func:`dynamics.model.write_model`."""
    return write_model(path, model)
