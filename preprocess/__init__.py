"""flexbody.preprocess — FE preprocessing (gmsh + DOLFINx + SLEPc) of flexible bodies.

Pipeline stages, one module each: :mod:`~preprocess.mesh` → :mod:`~preprocess.modes` →
:mod:`~preprocess.loads` → :mod:`~preprocess.geometric_stiffness` →
:mod:`~preprocess.invariants` → :mod:`~preprocess.export`, composed in
:func:`preprocess.pipeline.build_model`.  The model file is written through
``dynamics.model`` (the one schema module).
"""

__all__ = ["build_model", "load_spec"]


def __getattr__(name):
    if name == "build_model":
        from .pipeline import build_model

        return build_model
    if name == "load_spec":
        from .spec import load_spec

        return load_spec
    raise AttributeError(name)
