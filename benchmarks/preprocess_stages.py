"""Preprocess cost by stage, and what motion stiffness adds to a plain modal analysis.

Builds a solid cantilever model of about ``--dofs`` displacement DOFs (P2
hexahedra) and reports the wall time of every stage and the ratio

    (whole preprocess) / (modal analysis only: mesh + assembly + eigen-solve)

so the price of the 12 static solves, the geometric stiffness and the
invariants is visible as a number measured in one run on one machine.

    .venv/bin/python benchmarks/preprocess_stages.py [--dofs 50000] [--modes 10]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

MODAL_STAGES = ("mesh", "assemble K, M", "modes")


def spec_for_dofs(
    target_dofs: int, n_modes: int, *, order: int = 2, shape: str = "cantilever"
) -> dict:
    """The solid nearest ``target_dofs`` DOFs, hexahedra of ``order`` (1 or 2).

    ``shape``: ``"cantilever"`` (1 m × 0.02 × 0.04, n × m × 2m cells, n = 25 m: slender)
    or ``"cube"`` (1 m cube, n × n × n cells: compact, the fill a chunky CAD part has).
    """
    if shape not in ("cantilever", "cube"):
        raise ValueError(f"shape must be 'cantilever' or 'cube', not {shape!r}")
    counts = (lambda n: (25 * n, n, 2 * n)) if shape == "cantilever" else (lambda n: (n, n, n))

    def dofs(n: int) -> int:
        return 3 * int(np.prod([order * c + 1 for c in counts(n)]))

    nw = min(range(1, 200), key=lambda n: abs(dofs(n) - target_dofs))
    n_length, n_width, n_height = counts(nw)
    size = (1.0, 0.02, 0.04) if shape == "cantilever" else (1.0, 1.0, 1.0)
    return {
        "model": {"name": "bench"},
        "geometry": {
            "source": str(REPO / "meshes" / "cantilever.py"),
            "parameters": {
                "length": size[0],
                "width": size[1],
                "height": size[2],
                "n_length": n_length,
                "n_width": n_width,
                "n_height": n_height,
                "hex": True,
            },
        },
        "mesh": {"order": order, "element": "hex"},
        "materials": {"body": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
        "clamp": {"group": "clamp"},
        "modes": {"count": n_modes},
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dofs", type=int, default=50000)
    parser.add_argument("--modes", type=int, default=10)
    parser.add_argument("--json", type=Path, help="also write the numbers here")
    args = parser.parse_args(argv)

    from preprocess.pipeline import build_model
    from preprocess.spec import spec_from_dict

    spec = spec_from_dict(spec_for_dofs(args.dofs, args.modes), REPO)
    build_model(spec, quiet=True)  # warm the JIT cache so compile time is not measured
    report = build_model(spec, quiet=True)
    total = sum(report.timings.values())
    modal = sum(report.timings[s] for s in MODAL_STAGES)
    print(
        f"machine: {platform.machine()}, {platform.processor() or 'cpu'}; "
        f"{report.n_dofs} DOFs, {report.n_cells} cells, {report.model.n_modes} modes"
    )
    print(f"{'stage':<28s} {'seconds':>8s}")
    for name, seconds in report.timings.items():
        print(f"{name:<28s} {seconds:8.2f}")
    print(f"{'total':<28s} {total:8.2f}")
    print(f"ratio whole / modal-only = {total / modal:.2f}")
    if args.json:
        args.json.write_text(
            json.dumps(
                {"dofs": report.n_dofs, "timings": report.timings, "ratio": total / modal}, indent=1
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
