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
        stale = (
            args.rebuild
            or not model_path.exists()
            or any(p.exists() and p.stat().st_mtime > model_path.stat().st_mtime for p in inputs)
        )
        if stale:
            status = preprocess_main([str(spec_path), "-o", str(model_path)])
            if status:
                return status
        else:
            print(f"model {model_path} is up to date (use --rebuild to force)", file=sys.stderr)
    from dynamics.cli import main as dynamics_main

    out = args.output or str(REPO / "out" / scene_path.stem)
    return dynamics_main(["run", str(scene_path), "-o", out])


if __name__ == "__main__":
    sys.exit(main())
