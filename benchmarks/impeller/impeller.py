"""A small impeller: hub with thin pitched blades (gmsh OCC), for docs/validity.md §5.

``build(model, n_blades, hub_radius, hub_height, bore_radius, blade_span,
blade_chord, blade_thickness, pitch_deg, size)``: a steel-size hub about b3
(z ∈ [−h/2, h/2], bore of radius ``bore_radius``) fused with ``n_blades`` flat
blades from the hub to ``hub_radius + blade_span``, each a plate of chord
``blade_chord`` and thickness ``blade_thickness`` turned by ``pitch_deg`` about
its radial axis (0°: the blade lies in the plane of rotation; 90°: it contains
the spin axis).  Physical groups: volume "body", surface "clamp" (the bore).
Element size ``size`` everywhere.  ``axis_offset`` moves the part along b1, so
that the hub's axis no longer passes through O (the spin axis of a scene about b3).
"""

import math

import gmsh


def build(
    model,
    n_blades=3,
    hub_radius=0.04,
    hub_height=0.03,
    bore_radius=0.012,
    blade_span=0.16,
    blade_chord=0.03,
    blade_thickness=0.003,
    pitch_deg=45.0,
    size=0.01,
    axis_offset=0.0,
):
    occ = model.occ
    h = hub_height
    hub = occ.addCylinder(0, 0, -h / 2, 0, 0, h, hub_radius)
    bore = occ.addCylinder(0, 0, -h, 0, 0, 2 * h, bore_radius)
    occ.cut([(3, hub)], [(3, bore)])
    blades = []
    r0 = 0.8 * hub_radius  # blade root inside the hub
    length = hub_radius + blade_span - r0
    for i in range(n_blades):
        # plate along +x: x ∈ [r0, r0 + L], chord along y, thickness along z
        b = occ.addBox(
            r0, -blade_chord / 2, -blade_thickness / 2, length, blade_chord, blade_thickness
        )
        occ.rotate([(3, b)], 0, 0, 0, 1, 0, 0, math.radians(pitch_deg))
        occ.rotate([(3, b)], 0, 0, 0, 0, 0, 1, 2 * math.pi * i / n_blades)
        blades.append((3, b))
    out, _ = occ.fuse([(3, hub)], blades)
    if axis_offset:
        occ.translate(out, axis_offset, 0.0, 0.0)
    occ.synchronize()
    vols = [tag for dim, tag in out if dim == 3]
    clamp = []
    for _, tag in model.getEntities(2):
        x0, y0, z0, x1, y1, z1 = model.getBoundingBox(2, tag)
        x0, x1 = x0 - axis_offset, x1 - axis_offset
        if max(abs(x0), abs(x1), abs(y0), abs(y1)) < bore_radius * 1.001 and z1 - z0 > 0.9 * h:
            clamp.append(tag)
    model.setPhysicalName(3, model.addPhysicalGroup(3, vols), "body")
    model.setPhysicalName(2, model.addPhysicalGroup(2, clamp), "clamp")
    gmsh.option.setNumber("Mesh.MeshSizeMin", size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
