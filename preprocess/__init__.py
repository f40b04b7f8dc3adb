"""flexbody.preprocess — FE preprocessing of flexible bodies.

One build (:func:`preprocess.pipeline.build_model`) runs the stages — mesh →
:mod:`~preprocess.modal` → unit loads and static solves → :mod:`~preprocess.static_correction`
→ S⁽ᵏ⁾ → invariants → :mod:`~preprocess.export` — over the
:class:`~preprocess.discretization.Discretization` interface, implemented by the solid
family (:mod:`preprocess.solid`: gmsh + DOLFINx + SLEPc) and the structural family
(:mod:`preprocess.structural`: beams, shells, membranes, masses), and the mixed family
above both (:mod:`preprocess.mixed`: a solid coupled to beams/shells/masses).
:mod:`preprocess.auto` chooses the fidelity, :mod:`preprocess.reference` is the
full-order truth.  The model file is written through ``dynamics.model`` (the one schema
module).  The layering is written down in ``docs/architecture.md`` and checked by
import contracts (``pyproject.toml``, ``[tool.importlinter]``).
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
