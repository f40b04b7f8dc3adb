"""Spinning offset paraboloidal reflector on a boom (the paper's Fig. 1), solid elements.

``build(model, **parameters)`` adds, in inches, with B's spin axis b1 = x and O at
the origin, a chain of parts from the clamp to the reflector:

* **hub** — a solid cylinder along b1, x ∈ [0, ``hub_length``], radius
  ``hub_radius``; its face in the plane x = 0 through O is the physical surface
  **"clamp"** (where the antenna is attached to the spinning frame B).
* **boom** — a cruciform (two crossed plates, ``boom_width`` × ``boom_thickness``)
  on the spin axis from the hub to the tip fitting, x up to ``boom_tip_x``.  An
  open cruciform section is stiff in bending but soft in torsion, so the first
  mode is the reflector swinging *about the spin axis* (see docs/antenna.md for
  why that matters: it is the motion that dynamic stiffening protects).
* **fitting** (group "hub") — a cylinder along b1 at the boom tip, radius
  ``hub_radius``, length ``fitting_length``.
* **yoke** — a radial arm (solid rod, radius ``yoke_radius``) from the fitting's
  centre along b3 to a knee sphere (radius ``knee_radius``) behind the aperture
  centre, and a post along b1 from the knee to the pad on the reflector's back.
* **reflector** — an offset section of the paraboloid of revolution about b1
  ``x = vertex_x + (y² + z²) / (4 F)`` (vertex on b1, concave toward +b1, focus at
  ``vertex_x + F`` on the spin axis), placed so that it passes exactly through
  ``node_point`` = (255.6, 0, −89) in, the paper's output node 572.  The offset
  aperture is the cylinder parallel to b1 of radius ``aperture_radius`` about
  (y, z) = (0, ``aperture_center_z``).  The skin is ``skin_thickness`` thick
  (offset along the normal toward the back, −b1 side), so the reflecting (front)
  surface is the paraboloid itself; ``node_point`` is embedded in it, so the mesh
  has a node exactly there.  Behind the skin: a rim ring (``rim_width`` ×
  ``rim_depth``) along the aperture edge, ``n_ribs`` straight ribs across the
  aperture through its centre (in planes containing b1) and a round pad
  (``pad_radius`` × ``pad_depth``) at the centre where the post lands.

Physical volume groups (one per material): "hub", "boom", "yoke", "reflector".
Physical surface group: "clamp".  All volumes are fragmented together, so the
mesh is conforming across every interface; every junction is a rod ending on a
sphere, on a flat face or on a face it meets at a moderate angle (no slivers).

Mesh sizes are set per part on the geometry points (``size_reflector``,
``size_boom``, ``size_hub``); coarser values give a quick mesh for tests.
"""

from __future__ import annotations

import math

__all__ = ["build", "paraboloid_vertex_x"]


def paraboloid_vertex_x(node_point: tuple[float, float, float], focal_length: float) -> float:
    """x of the paraboloid's vertex so that its surface passes through ``node_point``.

    Parameters
    ----------
    node_point : (3,) floats
        A point of the reflecting surface, B components [in].
    focal_length : float
        F of ``x = vertex_x + (y² + z²) / (4 F)`` [in].

    Returns
    -------
    float
    """
    x, y, z = node_point
    return x - (y * y + z * z) / (4.0 * focal_length)


def _profile_points(vertex_x, focal_length, rho0, rho1, offset, n, beta):
    """Points of the paraboloid's meridian at polar angle ``beta`` (in the b2–b3 plane,
    from b2 toward b3), offset by ``offset`` along the back normal."""
    pts = []
    cb, sb = math.cos(beta), math.sin(beta)
    for i in range(n):
        rho = rho0 + (rho1 - rho0) * i / (n - 1)
        x = vertex_x + rho * rho / (4.0 * focal_length)
        slope = rho / (2.0 * focal_length)  # dx/dρ
        norm = math.hypot(1.0, slope)
        # front normal (toward the focus) is (1, −slope)/norm in (x, ρ); back = minus it
        r = rho + offset * slope / norm
        pts.append((x - offset / norm, r * cb, r * sb))
    return pts


def _revolved_layer(occ, vertex_x, focal_length, rho_range, beta_range, inner, outer, n=16):
    """Solid of revolution about b1 between the normal offsets ``inner`` < ``outer``.

    ``rho_range`` = (ρ0, ρ1) radial extent; ``beta_range`` = (β0, β1) polar angles
    swept [rad] (a full turn when β1 − β0 ≥ 2π).
    """
    beta0, beta1 = beta_range
    full = beta1 - beta0 >= 2.0 * math.pi - 1e-12
    tags = []
    for offset in (inner, outer):
        pts = _profile_points(vertex_x, focal_length, *rho_range, offset, n, beta0)
        tags.append([occ.addPoint(*p) for p in pts])
    front = occ.addSpline(tags[0])
    back = occ.addSpline(tags[1])
    occ.remove([(0, t) for pts in tags for t in pts[1:-1]])  # interpolation points only
    lo = occ.addLine(tags[0][0], tags[1][0])
    hi = occ.addLine(tags[0][-1], tags[1][-1])
    face = occ.addPlaneSurface([occ.addCurveLoop([front, hi, -back, -lo])])
    angle = 2.0 * math.pi if full else beta1 - beta0
    out = occ.revolve([(2, face)], 0, 0, 0, 1, 0, 0, angle)
    if full:  # the profile face is no longer a boundary of the solid
        occ.remove([(2, face)])
    return [e for e in out if e[0] == 3]


def build(
    model,
    node_point: tuple[float, float, float] = (255.6, 0.0, -89.0),
    focal_length: float = 120.0,
    aperture_center_z: float = -89.0,
    aperture_radius: float = 70.0,
    skin_thickness: float = 0.75,
    rim_width: float = 6.0,
    rim_depth: float = 4.0,
    n_ribs: int = 2,
    rib_thickness: float = 1.0,
    rib_depth: float = 3.0,
    rib_angle_offset_deg: float = 45.0,
    pad_radius: float = 12.0,
    pad_depth: float = 4.0,
    hub_radius: float = 14.0,
    hub_length: float = 6.0,
    boom_tip_x: float = 195.0,
    boom_width: float = 24.0,
    boom_thickness: float = 1.5,
    fitting_length: float = 16.0,
    yoke_radius: float = 5.0,
    knee_radius: float = 7.5,
    size_reflector: float = 9.0,
    size_boom: float = 8.0,
    size_hub: float = 6.0,
) -> None:
    """Add the antenna's geometry, physical groups and mesh sizes to a gmsh model.

    Parameters
    ----------
    model : gmsh.model
        The gmsh model (module) to add to; OpenCASCADE kernel.
    node_point : (3,) floats
        Point of the reflecting surface the mesh must have a node at [in];
        default the paper's node 572, (255.6, 0, −89).
    focal_length : float
        Focal length F of the paraboloid [in].
    aperture_center_z : float
        b3 coordinate of the offset aperture's centre (its b2 coordinate is 0) [in].
    aperture_radius : float
        Radius of the aperture (projected on the b2–b3 plane) [in].
    skin_thickness : float
        Reflector skin thickness, along the surface normal [in].
    rim_width, rim_depth : float
        Rim ring: radial width inside the aperture edge, depth behind the skin [in].
    n_ribs : int
        Number of straight ribs across the aperture (0 for none); rib i lies at
        ``rib_angle_offset_deg + 180° i / n_ribs`` in the b2–b3 plane.
    rib_thickness, rib_depth : float
        Rib thickness and depth behind the skin [in].
    rib_angle_offset_deg : float
        Direction of the first rib [deg]; the default 45° keeps ribs off the
        plane y = 0 of ``node_point``.
    pad_radius, pad_depth : float
        Round pad behind the aperture centre, where the yoke's post lands [in].
    hub_radius, hub_length : float
        Hub cylinder along b1 from x = 0 (also the fitting's radius) [in].
    boom_tip_x : float
        x where the boom meets the tip fitting [in].
    boom_width, boom_thickness : float
        Cruciform boom: width and thickness of each of its two plates [in].
    fitting_length : float
        Tip fitting length along b1 [in].
    yoke_radius, knee_radius : float
        Radius of the yoke's arm and post, and of the knee sphere [in].
    size_reflector, size_boom, size_hub : float
        Target element sizes [in]: reflector; boom and yoke; hub and fitting.
    """
    occ = model.occ
    vertex_x = paraboloid_vertex_x(node_point, focal_length)
    zc, ra = aperture_center_z, aperture_radius
    margin = 2.0 * rim_width
    rho_range = (max(abs(zc) - ra - margin, 1.0), abs(zc) + ra + margin)
    if ra + margin < abs(zc):  # sweep only the polar angles the aperture covers
        half = math.asin((ra + margin) / abs(zc))
        centre = -0.5 * math.pi if zc < 0 else 0.5 * math.pi
        beta_range = (centre - half, centre + half)
    else:
        beta_range = (0.0, 2.0 * math.pi)
    x_lo = vertex_x - 4.0 * (skin_thickness + rim_depth + rib_depth + pad_depth) - 10.0
    x_hi = vertex_x + rho_range[1] ** 2 / (4.0 * focal_length) + 10.0

    def layer(inner, outer):
        return _revolved_layer(occ, vertex_x, focal_length, rho_range, beta_range, inner, outer)

    def cylinder_b1(z, radius):
        return [(3, occ.addCylinder(x_lo, 0.0, z, x_hi - x_lo, 0.0, 0.0, radius))]

    # skin: paraboloidal layer ∩ aperture cylinder
    skin, _ = occ.intersect(layer(0.0, skin_thickness), cylinder_b1(zc, ra))
    # backing: rim (layer ∩ ring), ribs (layer ∩ slab ∩ inner cylinder), pad; fused
    ring, _ = occ.cut(cylinder_b1(zc, ra), cylinder_b1(zc, ra - rim_width))
    backing, _ = occ.intersect(layer(skin_thickness, skin_thickness + rim_depth), ring)
    extra = []
    for i in range(n_ribs):
        slab = occ.addBox(x_lo, -ra, zc - 0.5 * rib_thickness, x_hi - x_lo, 2 * ra, rib_thickness)
        angle = math.radians(rib_angle_offset_deg + 180.0 * i / n_ribs)
        occ.rotate([(3, slab)], 0.0, 0.0, zc, 1.0, 0.0, 0.0, angle)
        rib, _ = occ.intersect(layer(skin_thickness, skin_thickness + rib_depth), [(3, slab)])
        rib, _ = occ.intersect(rib, cylinder_b1(zc, ra - rim_width))
        extra += rib
    pad, _ = occ.intersect(
        layer(skin_thickness, skin_thickness + pad_depth), cylinder_b1(zc, pad_radius)
    )
    extra += pad
    backing, _ = occ.fuse(backing, extra)
    reflector = skin + backing

    # hub, cruciform boom (ends buried in the hub and the fitting, trimmed below), fitting
    hub = [(3, occ.addCylinder(0.0, 0.0, 0.0, hub_length, 0.0, 0.0, hub_radius))]
    fitting = [(3, occ.addCylinder(boom_tip_x, 0.0, 0.0, fitting_length, 0.0, 0.0, hub_radius))]
    x0, x1 = 0.5 * hub_length, boom_tip_x + 0.5 * fitting_length
    w, t = boom_width, boom_thickness
    plate_y = occ.addBox(x0, -0.5 * w, -0.5 * t, x1 - x0, w, t)
    plate_z = occ.addBox(x0, -0.5 * t, -0.5 * w, x1 - x0, t, w)
    boom, _ = occ.fuse([(3, plate_y)], [(3, plate_z)])
    boom, _ = occ.cut(boom, hub + fitting, removeTool=False)

    # yoke: radial arm fitting → knee, post knee → pad (each buried, trimmed below)
    x_knee = boom_tip_x + 0.5 * fitting_length
    knee = [(3, occ.addSphere(x_knee, 0.0, zc, knee_radius))]
    arm = [(3, occ.addCylinder(x_knee, 0.0, 0.0, 0.0, 0.0, zc, yoke_radius))]
    rho_c = abs(zc)
    slope = rho_c / (2.0 * focal_length)
    x_pad = (
        vertex_x
        + rho_c**2 / (4.0 * focal_length)
        - 0.5 * (skin_thickness + pad_depth) * (math.hypot(1.0, slope))
    )
    post = [(3, occ.addCylinder(x_knee, 0.0, zc, x_pad - x_knee, 0.0, 0.0, yoke_radius))]
    yoke, _ = occ.cut(arm + post, fitting + knee + reflector, removeTool=False)
    yoke += knee

    parts = {"hub": hub + fitting, "boom": boom, "yoke": yoke, "reflector": reflector}
    everything = [e for group in parts.values() for e in group]
    _, children = occ.fragment(everything, [])
    occ.synchronize()
    groups: dict[str, list[int]] = {}
    seen: set[int] = set()
    for name, ents in parts.items():
        tags = {t for e in ents for d, t in children[everything.index(e)] if d == 3}
        groups[name] = sorted(tags - seen)  # a shared piece keeps the first group
        seen |= tags
    for dim in (2, 1, 0):  # construction leftovers would become orphan mesh nodes
        stray = [e for e in model.getEntities(dim) if not len(model.getAdjacencies(*e)[0])]
        if stray:
            occ.remove(stray)
            occ.synchronize()

    # the front (reflecting) surface carries node_point: embed it as a mesh vertex
    best, best_d = None, math.inf
    for tag in groups["reflector"]:
        for _, s in model.getBoundary([(3, tag)], oriented=False):
            p = model.getClosestPoint(2, s, list(node_point))[0]
            d = math.dist(p, node_point)
            if d < best_d:
                best, best_d = s, d
    if best is None or best_d > 1e-3 * aperture_radius:
        raise ValueError(
            f"node_point {node_point} is not on the reflector (closest: {best_d:.3g} in)"
        )
    point = occ.addPoint(*node_point)
    occ.synchronize()
    model.mesh.embed(0, [point], 2, best)

    sizes = {"hub": size_hub, "boom": size_boom, "yoke": size_boom, "reflector": size_reflector}
    for name, size in sizes.items():
        pts = model.getBoundary([(3, t) for t in groups[name]], combined=False, recursive=True)
        model.mesh.setSize(pts, size)
    model.mesh.setSize([(0, point)], size_reflector)

    clamp = []
    for _, s in model.getBoundary([(3, t) for t in groups["hub"]], oriented=False):
        b = model.getBoundingBox(2, s)
        if abs(b[0]) < 1e-6 * hub_radius and abs(b[3]) < 1e-6 * hub_radius:
            clamp.append(s)
    for name, tags in groups.items():
        model.setPhysicalName(3, model.addPhysicalGroup(3, tags), name)
    model.setPhysicalName(2, model.addPhysicalGroup(2, clamp), "clamp")
