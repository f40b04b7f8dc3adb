"""A cantilever beam carrying a (stiff) solid block at its tip, coupled by RBE2/RBE3.

``build(model, length, block_x, block_y, block_z, n_beam)``: the beam is the curve
(0,0,0)–(length,0,0) (group "beam", ``n_beam`` elements; root point "root" = the
clamp, tip point "tip"); the block [length, length + block_x] × [−block_y/2,
block_y/2] × [−block_z/2, block_z/2] (volume group "block") whose face x1 = length is
"tip_face".  The beam's tip lies on that face, but it is its own point: the block is
attached only through the coupling.
"""


def build(model, length=1.0, block_x=0.1, block_y=0.08, block_z=0.12, n_beam=20):
    occ = model.occ
    block = occ.addBox(length, -block_y / 2, -block_z / 2, block_x, block_y, block_z)
    root, tip = occ.addPoint(0.0, 0.0, 0.0), occ.addPoint(length, 0.0, 0.0)
    line = occ.addLine(root, tip)
    occ.synchronize()
    tol = 1e-5 * length
    face = []
    for _, tag in model.getEntities(2):
        x0, _, _, x1, _, _ = model.getBoundingBox(2, tag)
        if abs(x0 - length) < tol and abs(x1 - length) < tol:
            face.append(tag)
    model.mesh.setTransfiniteCurve(line, n_beam + 1)
    model.setPhysicalName(3, model.addPhysicalGroup(3, [block]), "block")
    model.setPhysicalName(2, model.addPhysicalGroup(2, face), "tip_face")
    model.setPhysicalName(1, model.addPhysicalGroup(1, [line]), "beam")
    model.setPhysicalName(0, model.addPhysicalGroup(0, [root]), "root")
    model.setPhysicalName(0, model.addPhysicalGroup(0, [tip]), "tip")
