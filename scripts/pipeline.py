"""Alias of ``flexbody run``: ``python scripts/pipeline.py SCENE [-o OUTDIR] [--rebuild]``.

Kept so that older instructions keep working; the command is ``flexbody run``
(:mod:`flexbody.pipeline`).  Needs the project installed (``make setup``).
"""

from __future__ import annotations

import sys

from flexbody.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", *sys.argv[1:]]))
