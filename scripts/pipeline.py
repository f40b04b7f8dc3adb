"""Run a scene end to end: build its model with preprocess if needed, then simulate.

Usage::

    python scripts/pipeline.py SCENE [-o OUTDIR] [--rebuild]

SCENE is a scene file or the name of one in ``scenes/``.  The scene's
``[scene] spec`` names the preprocess spec of its model; the model file is
(re)built when it is missing or older than the spec or its geometry source.
This is the Docker image's entry point and what ``make demo`` runs.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def _resolve_scene(name: str) -> Path:
    path = Path(name)
    if path.is_file():
        return path
    candidate = REPO / "scenes" / f"{name}.toml"
    if candidate.is_file():
        return candidate
    known = sorted(p.stem for p in (REPO / "scenes").glob("*.toml"))
    raise SystemExit(f"error: no scene {name!r}; known scenes: {', '.join(known)}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pipeline", description=__doc__.splitlines()[0])
    parser.add_argument("scene", help="scene file or name in scenes/")
    parser.add_argument("-o", "--output", help="output folder (default out/<scene name>)")
    parser.add_argument("--rebuild", action="store_true", help="rebuild the model regardless")
    args = parser.parse_args(argv)

    scene_path = _resolve_scene(args.scene)
    raw = tomllib.loads(scene_path.read_text()).get("scene", {})
    model_path = (scene_path.parent / raw.get("model", "")).resolve()
    spec_name = raw.get("spec")
    if spec_name:
        spec_path = (scene_path.parent / spec_name).resolve()
        from preprocess.cli import main as preprocess_main
        from preprocess.spec import load_spec

        try:
            spec = load_spec(spec_path)
            inputs = [spec_path, spec.mesh.source]
        except Exception:
            inputs = [spec_path]
        auto = raw.get("fidelity", "manual") == "auto"
        if auto:
            inputs.append(scene_path)  # the automatic choice depends on the scene too
        stale = (
            args.rebuild
            or not model_path.exists()
            or any(p.exists() and p.stat().st_mtime > model_path.stat().st_mtime for p in inputs)
            or _lacks_point_matrices(model_path, scene_path)
        )
        if stale and auto:
            tolerance = float(raw.get("tolerance", 0.01))
            status = _build_auto(spec_path, scene_path, model_path, tolerance)
            if status:
                return status
        elif stale:
            status = preprocess_main(
                [str(spec_path), "-o", str(model_path), "--output-points", str(scene_path)]
            )
            if status:
                return status
        else:
            print(f"model {model_path} is up to date (use --rebuild to force)", file=sys.stderr)
    from dynamics.cli import main as dynamics_main

    out = args.output or str(REPO / "out" / scene_path.stem)
    extra = []
    integrator = tomllib.loads(scene_path.read_text()).get("integrator", {})
    if raw.get("fidelity") == "auto" and "dt" not in integrator:
        from dynamics.model import read_model

        dt = read_model(model_path).metadata.get("auto_time_step")
        if dt:
            extra = ["--dt", str(dt)]
    return dynamics_main(["run", str(scene_path), "-o", out, *extra])


def _lacks_point_matrices(model_path: Path, scene_path: Path) -> bool:
    """True when the model exists but some scene point has no second-order matrices."""
    from dynamics.errors import FlexbodyError
    from dynamics.model import read_model
    from dynamics.scene import load_scene_point_positions, nearest_node

    try:
        model = read_model(model_path)
        positions = load_scene_point_positions(scene_path)
    except FlexbodyError:
        return False  # let the build or the run report it
    have = set(model.second_order_nodes.tolist())
    missing = any(nearest_node(model.nodes, p)[0] not in have for p in positions)
    if missing:
        print(
            f"model {model_path} lacks second-order matrices for the scene's points: rebuilding",
            file=sys.stderr,
        )
    return missing


def _build_auto(spec_path: Path, scene_path: Path, model_path: Path, tolerance: float) -> int:
    """``fidelity = "auto"``: choose, report why, build the chosen model."""
    from dynamics.errors import FlexbodyError
    from dynamics.scene import load_scene_motion, load_scene_point_positions
    from preprocess.fidelity import choose_fidelity
    from preprocess.report import summary_table
    from preprocess.spec import load_spec

    try:
        spec = load_spec(spec_path)
        motion, duration = load_scene_motion(scene_path)
        print(f"fidelity = auto (tolerance {tolerance:g}) for {scene_path.name}:", file=sys.stderr)
        choice = choose_fidelity(
            spec,
            motion,
            duration,
            tolerance,
            output_points=load_scene_point_positions(scene_path),
        )
        for line in choice.reasons:
            print(f"  {line}", file=sys.stderr)
        report = choice.report  # the model built with the chosen settings
    except FlexbodyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from dynamics.model import write_model

    model = report.model
    model.metadata["fidelity"] = "auto"
    model.metadata["auto_time_step"] = float(choice.time_step)
    model.metadata["auto_reasons"] = " | ".join(choice.reasons)
    report.output = write_model(model_path, model)
    print(summary_table(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
