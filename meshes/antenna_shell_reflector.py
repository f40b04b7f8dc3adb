"""The solid antenna (meshes/antenna.py) with its reflector skin as a SHELL surface.

``build(model, **parameters)`` builds exactly the geometry of ``meshes/antenna.py``
(same parameters, same solid hub, boom, tip fitting, yoke — arm, knee sphere, post —
and the reflector's backing: rim ring, ribs and pad), then replaces the 0.75-in solid
skin by the surface that was the skin's **back face**, the surface the backing stands on:

* the skin volume is removed (it is the reflector volume with a face on the reflecting
  paraboloid, normal offset 0); its back face (normal offset ``skin_thickness``) stays,
  split by the fragment into the backing's footprints and the free skin between them;
* that back face is the physical surface group **"skin"** (for a shell of thickness
  ``skin_thickness``); its footprint pieces are also faces of the solid backing, so the
  shell and the solid share their nodes there (a ``shared`` coupling ties them);
* the volume groups "hub", "boom", "yoke", "reflector" (now the backing only) and the
  surface "clamp" are those of ``meshes/antenna.py``.

Modelling consequences (docs/antenna.md, "Solid antenna with a shell reflector"): the
shell's mid-surface lies on the backing's front face, i.e. ``skin_thickness / 2``
behind the solid skin's mid-surface, so the skin's mass sits 0.375 in further back and,
over the footprints, the shell and the backing overlap by half the skin thickness (the
total mass is unchanged: shell ``t`` + backing as before).  The reflecting surface is
no longer a mesh surface: the paper's node 572 is not a node of this model.
"""

from __future__ import annotations

import inspect
import math
import runpy
from pathlib import Path

__all__ = ["build", "normal_offset"]

_SOLID = runpy.run_path(str(Path(__file__).with_name("antenna.py")))


def normal_offset(point, vertex_x: float, focal_length: float) -> float:
    """Distance of ``point`` behind the paraboloid ``x = vertex_x + ρ²/(4F)`` along its normal.

    First order in the offset (exact to O(offset²/F)): a point at offset e behind the
    surface point at radius ρ₀ has ``x_p(ρ) − x = e √(1 + (ρ/2F)²)``.

    Parameters
    ----------
    point : (3,) floats
        B components [in].
    vertex_x, focal_length : float
        The paraboloid [in].

    Returns
    -------
    float
        Offset toward −b1 (the back) [in].
    """
    x, y, z = point
    rho = math.hypot(y, z)
    return (vertex_x + rho * rho / (4.0 * focal_length) - x) / math.hypot(
        1.0, rho / (2.0 * focal_length)
    )


def _face_offset(model, face: int, vertex_x: float, focal_length: float) -> float:
    """Normal offset of a face's parametric midpoint (on its underlying surface)."""
    lo, hi = model.getParametrizationBounds(2, face)
    mid = [0.5 * (a + b) for a, b in zip(lo, hi, strict=True)]
    return normal_offset(model.getValue(2, face, mid), vertex_x, focal_length)


def build(model, **parameters) -> None:
    """Add the antenna with a shell skin: solid parts, the "skin" surface, groups, sizes.

    Parameters
    ----------
    model : gmsh.model
        The gmsh model (module) to add to; OpenCASCADE kernel.
    **parameters
        ``meshes/antenna.py``'s ``build`` parameters (same defaults).

    Raises
    ------
    RuntimeError
        The skin volume or its back face is not found (a geometry change broke the
        classification by normal offset).
    """
    signature = inspect.signature(_SOLID["build"]).parameters
    defaults = {k: p.default for k, p in signature.items() if k != "model"}
    unknown = sorted(set(parameters) - set(defaults))
    if unknown:
        raise TypeError(f"antenna_shell_reflector.build: unknown parameter(s) {unknown}")
    p = {**defaults, **parameters}
    _SOLID["build"](model, **parameters)
    vertex_x = _SOLID["paraboloid_vertex_x"](p["node_point"], p["focal_length"])
    thickness = p["skin_thickness"]

    groups = {
        (dim, model.getPhysicalName(dim, tag)): [
            int(t) for t in model.getEntitiesForPhysicalGroup(dim, tag)
        ]
        for dim, tag in model.getPhysicalGroups()
    }
    skin_volumes, back_faces = [], []
    for volume in groups[(3, "reflector")]:
        faces = [abs(s) for _, s in model.getBoundary([(3, volume)], oriented=False)]
        offsets = {s: _face_offset(model, s, vertex_x, p["focal_length"]) for s in faces}
        if min(abs(o) for o in offsets.values()) < 0.25 * thickness:  # on the paraboloid
            skin_volumes.append(volume)
            back_faces += [s for s, o in offsets.items() if abs(o - thickness) < 0.25 * thickness]
    if not skin_volumes or not back_faces:
        raise RuntimeError("antenna_shell_reflector: the skin volume or its back face not found")
    backing = [v for v in groups[(3, "reflector")] if v not in skin_volumes]

    model.removePhysicalGroups()
    for _, name in groups:
        model.removePhysicalName(name)
    model.occ.remove([(3, v) for v in skin_volumes])  # the volume only: its faces stay
    model.occ.synchronize()
    keep = set(back_faces)
    for _, v in model.getEntities(3):
        keep |= {abs(s) for _, s in model.getBoundary([(3, v)], oriented=False)}
    stray = [(2, s) for _, s in model.getEntities(2) if s not in keep]
    model.occ.remove(stray)  # the skin's front and side faces (their curves below)
    model.occ.synchronize()
    for dim in (1, 0):  # the embedded node-572 point and other leftovers
        stray = [e for e in model.getEntities(dim) if not len(model.getAdjacencies(*e)[0])]
        if stray:
            model.occ.remove(stray)
            model.occ.synchronize()
    groups[(3, "reflector")] = backing
    groups[(2, "skin")] = sorted(back_faces)
    for (dim, name), tags in groups.items():
        model.setPhysicalName(dim, model.addPhysicalGroup(dim, tags), name)
    points = model.getBoundary([(2, s) for s in back_faces], combined=False, recursive=True)
    model.mesh.setSize(sorted({e for e in points if e[0] == 0}), p["size_reflector"])


# the solid script's parameters and defaults, for the spec loader's checks of [geometry]
# parameters (names, counts) and for help()
build.__signature__ = inspect.signature(_SOLID["build"])
