"""Spinning offset paraboloidal antenna (the paper's Fig. 1) as a structural assemblage.

The mixed counterpart of ``meshes/antenna.py`` (solid elements): the same layout in
inches, B's spin axis b1 = x, O at the origin, built from shells, beams and rigid
mass inclusions — the kind of model the paper used ("rods, beams, membranes and
rigid mass inclusions"):

* **boom** (1-D, group "boom") — a beam on the spin axis from O (physical point
  **"clamp"**, where the antenna is attached to the spinning frame B) to the tip
  fitting at x = ``boom_tip_x``.  Its section (set in the spec) is an open cruciform:
  stiff in bending, soft in torsion, so the first mode is the reflector swinging
  *about the spin axis* (docs/antenna.md explains why that matters).
* **hub** (0-D, group "hub") — the tip fitting as a rigid mass inclusion at the
  boom tip (mass and inertia in the spec).
* **yoke** (1-D, group "yoke") — a radial arm from the boom tip along −b3 to the
  knee at (``boom_tip_x``, 0, ``aperture_center_z``) and a post along +b1 from the
  knee to the aperture centre on the reflector.
* **feed strut** (1-D, group "feed_strut") — a beam on the spin axis from the boom
  tip to the paraboloid's focus, where the **feed** (0-D, group "feed") is a rigid
  mass inclusion.
* **reflector** (2-D, group "reflector") — the offset section of the paraboloid of
  revolution about b1, ``x = vertex_x + (y² + z²)/(4 F)`` (vertex on b1, focus at
  ``vertex_x + F``), placed so that it passes exactly through ``node_point`` =
  (255.6, 0, −89) in (the paper's node 572); the aperture is the cylinder ∥ b1 of
  radius ``aperture_radius`` about (y, z) = (0, ``aperture_center_z``).  With the
  default aperture centre the node is the aperture centre itself, where the post
  lands and the ribs cross, so the mesh has a node exactly there.
* **rim** (1-D, group "rim") — beams along the aperture edge; **ribs** (1-D, group
  "ribs") — ``n_ribs`` beams across the aperture through its centre, on the
  reflector surface (its intersection with planes containing the line ∥ b1 through
  the aperture centre; rib i at ``rib_angle_offset_deg + 180° i / n_ribs``).

Rim, ribs and post are on the reflector's mid-surface (their eccentricity behind the
skin is neglected).  Every part is fragmented together, so the families share nodes
at every junction.  Mesh sizes: ``size_reflector`` on the reflector, rim and ribs,
``size_beam`` on the boom, yoke and feed strut.
"""

from __future__ import annotations

import math
import runpy
from pathlib import Path

import numpy as np

__all__ = ["build", "paraboloid_vertex_x"]

# the reflector is placed exactly as in the solid model (one definition of it)
paraboloid_vertex_x = runpy.run_path(str(Path(__file__).with_name("antenna.py")))[
    "paraboloid_vertex_x"
]


def _reflector_surface(occ, vertex_x, focal_length, zc, ra, margin):
    """The paraboloid patch about the aperture (surface of revolution about b1)."""
    rho0, rho1 = max(abs(zc) - ra - margin, 1.0), abs(zc) + ra + margin
    half = math.asin(min((ra + margin) / abs(zc), 1.0)) if zc else math.pi
    centre = -0.5 * math.pi if zc < 0 else 0.5 * math.pi
    beta0 = centre - half
    n = 24
    pts = []
    for i in range(n):
        rho = rho0 + (rho1 - rho0) * i / (n - 1)
        x = vertex_x + rho * rho / (4.0 * focal_length)
        pts.append(occ.addPoint(x, rho * math.cos(beta0), rho * math.sin(beta0)))
    meridian = occ.addSpline(pts)
    occ.remove([(0, t) for t in pts[1:-1]])
    out = occ.revolve([(1, meridian)], 0, 0, 0, 1, 0, 0, 2.0 * half)
    return [e for e in out if e[0] == 2]


def build(
    model,
    node_point: tuple[float, float, float] = (255.6, 0.0, -89.0),
    focal_length: float = 120.0,
    aperture_center_z: float = -89.0,
    aperture_radius: float = 70.0,
    n_ribs: int = 2,
    rib_angle_offset_deg: float = 45.0,
    boom_tip_x: float = 203.0,
    size_reflector: float = 8.0,
    size_beam: float = 12.0,
) -> None:
    """Add the mixed antenna's geometry, physical groups and mesh sizes to a gmsh model.

    Parameters
    ----------
    model : gmsh.model
        The gmsh model (module) to add to; OpenCASCADE kernel.
    node_point : (3,) floats
        A point of the reflecting surface [in]; default the paper's node 572.
    focal_length : float
        Focal length F of the paraboloid [in].
    aperture_center_z : float
        b3 coordinate of the offset aperture's centre (its b2 coordinate is 0) [in].
    aperture_radius : float
        Radius of the aperture projected on the b2–b3 plane [in].
    n_ribs : int
        Number of ribs across the aperture (0 for none).
    rib_angle_offset_deg : float
        Direction of the first rib in the b2–b3 plane [deg].
    boom_tip_x : float
        x of the boom tip (hub mass, yoke and feed strut start there) [in].
    size_reflector, size_beam : float
        Target element sizes [in]: reflector, rim and ribs; boom, yoke and feed strut.
    """
    occ = model.occ
    vertex_x = paraboloid_vertex_x(node_point, focal_length)
    zc, ra = aperture_center_z, aperture_radius
    rho_c = abs(zc)
    x_centre = vertex_x + rho_c**2 / (4.0 * focal_length)
    x_focus = vertex_x + focal_length
    x_lo, x_hi = vertex_x - 50.0, vertex_x + (rho_c + ra) ** 2 / (4.0 * focal_length) + 50.0

    patch = _reflector_surface(occ, vertex_x, focal_length, zc, ra, margin=10.0)
    aperture = [(3, occ.addCylinder(x_lo, 0.0, zc, x_hi - x_lo, 0.0, 0.0, ra))]
    reflector, _ = occ.intersect(patch, aperture)
    cutters = []
    for i in range(n_ribs):
        plane = occ.addRectangle(x_lo, -2.0 * ra, 0.0, x_hi - x_lo, 4.0 * ra)
        # the rectangle spans b1 and b2 at z = 0: move it to the aperture axis, turn it
        angle = math.radians(rib_angle_offset_deg + 180.0 * i / n_ribs)
        occ.translate([(2, plane)], 0.0, 0.0, zc)
        occ.rotate([(2, plane)], 0.0, 0.0, zc, 1.0, 0.0, 0.0, angle)
        cutters.append((2, plane))

    # imprint the rib curves on the reflector, then drop the cutting planes (before the
    # beams exist: the post lies on the planes' common line and would go with them)
    if cutters:
        n_reflector = len(reflector)
        _, children = occ.fragment(reflector, cutters)
        reflector = sorted({e for c in children[:n_reflector] for e in c if e[0] == 2})
        others = {e for c in children[n_reflector:] for e in c if e[0] == 2} - set(reflector)
        occ.remove(sorted(others), recursive=True)

    def point(x, y, z):
        return occ.addPoint(x, y, z)

    origin = point(0.0, 0.0, 0.0)
    tip = point(boom_tip_x, 0.0, 0.0)
    knee = point(boom_tip_x, 0.0, zc)
    centre = point(x_centre, 0.0, zc)
    focus = point(x_focus, 0.0, 0.0)
    boom = [(1, occ.addLine(origin, tip))]
    yoke = [(1, occ.addLine(tip, knee)), (1, occ.addLine(knee, centre))]
    feed_strut = [(1, occ.addLine(tip, focus))]

    objects = reflector + boom + yoke + feed_strut
    _, children = occ.fragment(objects, [])
    occ.synchronize()

    def pieces(entities, dim):
        return sorted({t for e in entities for d, t in children[objects.index(e)] if d == dim})

    reflector_faces = pieces(reflector, 2)
    reflector_curves: dict[int, int] = {}
    for face in reflector_faces:
        for _, curve in model.getBoundary([(2, face)], oriented=False):
            reflector_curves[abs(curve)] = reflector_curves.get(abs(curve), 0) + 1
    rim = sorted(c for c, n in reflector_curves.items() if n == 1)
    ribs = sorted(c for c, n in reflector_curves.items() if n >= 2)

    # points after the boolean operations (tags may have changed): locate by position
    def point_at(x, y, z, tol=1e-3):
        target = np.array([x, y, z])
        found = [
            t
            for _, t in model.getEntities(0)
            if np.abs(np.asarray(model.getValue(0, t, [])) - target).max() < tol
        ]
        if len(found) != 1:
            raise RuntimeError(f"expected one geometry point at {(x, y, z)}, found {found}")
        return found[0]

    boom_curves = pieces(boom, 1)
    yoke_curves = pieces(yoke, 1)
    feed_curves = pieces(feed_strut, 1)
    groups = [
        (2, reflector_faces, "reflector"),
        (1, rim, "rim"),
        (1, ribs, "ribs"),
        (1, boom_curves, "boom"),
        (1, yoke_curves, "yoke"),
        (1, feed_curves, "feed_strut"),
        (0, [point_at(0.0, 0.0, 0.0)], "clamp"),
        (0, [point_at(boom_tip_x, 0.0, 0.0)], "hub"),
        (0, [point_at(x_focus, 0.0, 0.0)], "feed"),
        (0, [point_at(x_centre, 0.0, zc)], "node572"),
    ]
    for dim, tags, name in groups:
        model.setPhysicalName(dim, model.addPhysicalGroup(dim, list(tags)), name)
    fine = model.getBoundary([(2, f) for f in reflector_faces], combined=False, recursive=True)
    model.mesh.setSize(model.getEntities(0), size_beam)
    model.mesh.setSize(sorted({e for e in fine if e[0] == 0}), size_reflector)
