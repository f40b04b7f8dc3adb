"""Structural element families for flexbody: beams, shells/membranes, lumped masses.

A self-contained numpy/scipy FE (DOLFINx 0.5 cannot mix cell dimensions in one
mesh) producing the same :class:`dynamics.model.FlexibleBodyModel` as the solid
pipeline, with all 21 load sets (12 inertia forces, 9 inertia couples) and the
rotational mode shapes ``psi``.

Modules: :mod:`.spec` (``[groups.<name>]`` tables), :mod:`.mesh` (gmsh cells by
physical group), :mod:`.beam`, :mod:`.shell`, :mod:`.mass` (element blocks),
:mod:`.assembly`, :mod:`.modes` (one LU for modes and static solves),
:mod:`.loads`, :mod:`.geometric_stiffness`, :mod:`.invariants` and
:mod:`.pipeline` (:func:`build_structural_model`).
"""

__all__ = ["build_structural_model", "uses_structural_families"]


def __getattr__(name):
    if name in __all__:
        from . import pipeline

        return getattr(pipeline, name)
    raise AttributeError(name)
