"""List a geometry's volumes and faces (bounding boxes, areas) so users can write selectors."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import gmsh

from dynamics.errors import InputError

from .mesh import CAD_SUFFIXES

__all__ = ["GeometryEntity", "list_entities", "format_entities"]


@dataclass(frozen=True)
class GeometryEntity:
    """One volume (dim 3) or face (dim 2) of a CAD part."""

    dim: int
    tag: int
    bounding_box: tuple[float, float, float, float, float, float]
    measure: float  # volume or area [length³ or length²]
    physical_groups: tuple[str, ...]


def list_entities(path: str | Path) -> list[GeometryEntity]:
    """Volumes and faces of a STEP/IGES/BREP file (or a .geo script)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix not in (*CAD_SUFFIXES, ".geo", ".msh"):
        raise InputError(
            f"{path}: not a CAD file (expected one of {', '.join(CAD_SUFFIXES)}, .geo or .msh)"
        )
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        try:
            if suffix in CAD_SUFFIXES:
                gmsh.model.add(path.stem)
                gmsh.model.occ.importShapes(str(path))
                gmsh.model.occ.synchronize()
            else:
                gmsh.open(str(path))
        except Exception as exc:
            raise InputError(f"{path}: gmsh could not read it ({exc})") from exc
        groups: dict[tuple[int, int], list[str]] = {}
        for dim in (2, 3):
            for d, ptag in gmsh.model.getPhysicalGroups(dim):
                name = gmsh.model.getPhysicalName(d, ptag) or str(ptag)
                for ent in gmsh.model.getEntitiesForPhysicalGroup(d, ptag):
                    groups.setdefault((d, int(ent)), []).append(name)
        out = []
        for dim in (3, 2):
            for _, tag in gmsh.model.getEntities(dim):
                box = tuple(float(v) for v in gmsh.model.getBoundingBox(dim, tag))
                try:
                    measure = float(gmsh.model.occ.getMass(dim, tag))
                except Exception:
                    measure = float("nan")
                out.append(
                    GeometryEntity(dim, tag, box, measure, tuple(groups.get((dim, tag), ())))
                )
        if not out:
            raise InputError(f"{path}: the file holds no faces or volumes")
        return out
    finally:
        gmsh.finalize()


def format_entities(entities: list[GeometryEntity]) -> str:
    """A table: kind, tag, bounding box, volume/area, physical groups."""
    lines = [
        f"{'kind':<7}{'tag':>5}  {'bounding box (xmin ymin zmin / xmax ymax zmax)':<62}"
        f"{'size':>12}  groups"
    ]
    for e in entities:
        b = e.bounding_box
        kind = "volume" if e.dim == 3 else "face"
        box = f"{b[0]:9.4g} {b[1]:9.4g} {b[2]:9.4g} / {b[3]:9.4g} {b[4]:9.4g} {b[5]:9.4g}"
        lines.append(
            f"{kind:<7}{e.tag:>5}  {box:<62}{e.measure:12.5g}  {', '.join(e.physical_groups)}"
        )
    n_vol = sum(e.dim == 3 for e in entities)
    n_face = sum(e.dim == 2 for e in entities)
    lines.append(
        f"{n_vol} volume(s), {n_face} face(s); select clamp faces in the spec's [clamp] "
        "table by plane, box, nearest or surfaces = [tags]"
    )
    return "\n".join(lines)
