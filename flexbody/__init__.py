"""flexbody — the one command over both packages (``flexbody build|run|inspect|...``).

The umbrella command lives in its own package because of the layering:
``dynamics`` never imports ``preprocess`` (a plain ``pip install`` must simulate
without FEniCSx), and ``preprocess`` is a stage, not a front end; only a package
above both may import both.  :mod:`flexbody.cli` is the parser and
:mod:`flexbody.pipeline` the build-if-stale logic of ``flexbody run``.
"""

__all__: list[str] = []
