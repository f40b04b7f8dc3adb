"""Build of flexbody's optional C extension; all metadata lives in pyproject.toml.

``flexbody.dynamics._compiled_loops`` (``flexbody/dynamics/_compiled_loops.c``) is the
generalized-α step loop of the prescribed-motion system and that of a parameter sweep,
compiled ahead of time: it imports in about a millisecond, so every run uses it.  It is
``optional``: where no C compiler works the install goes on without it and the loops run
on numba or numpy (same answers).  ``-ffp-contract=off`` keeps the compiler from fusing a
multiply and an add, so that the loops give the numbers of their Python source (tested);
``-fno-wrapv`` undoes the ``-fwrapv`` of Python's own flags, which keeps the compiler from
vectorizing the loops' index arithmetic (the loops are 1.3-1.7x slower with it).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "flexbody.dynamics._compiled_loops",
            ["flexbody/dynamics/_compiled_loops.c"],
            optional=True,
            extra_compile_args=["-O3", "-ffp-contract=off", "-fno-wrapv"],
        )
    ]
)
