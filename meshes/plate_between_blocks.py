"""A shell strip whose two ends are conformal with two clamped solid blocks.

``build(model, length, width, block, margin)``: the plate [0, length] × [−width/2,
width/2] at x3 = 0 (surface group "plate"); blocks [−block, 0] and [length,
length + block] along b1, × [−width/2 − margin, width/2 + margin] × [−block/2,
block/2] (volume group "blocks"), clamped on their outer faces x1 = −block and
x1 = length + block (surface group "clamp").  The geometry is fragmented, so the
plate's end edges are imprinted on the blocks' faces and both meshes share their nodes.
"""


def build(model, length=0.4, width=0.1, block=0.03, margin=0.01):
    occ = model.occ
    y0, y1 = -width / 2 - margin, width / 2 + margin
    left = occ.addBox(-block, y0, -block / 2, block, y1 - y0, block)
    right = occ.addBox(length, y0, -block / 2, block, y1 - y0, block)
    plate = occ.addRectangle(0.0, -width / 2, 0.0, length, width)
    occ.fragment([(3, left), (3, right)], [(2, plate)])
    occ.synchronize()
    tol = 1e-5 * length
    plates, clamp = [], []
    for _, tag in model.getEntities(2):
        x0, _, z0, x1, _, z1 = model.getBoundingBox(2, tag)
        if abs(z1 - z0) < tol and x0 > -tol and x1 < length + tol:
            plates.append(tag)
        elif (abs(x0 + block) < tol and abs(x1 + block) < tol) or (
            abs(x0 - length - block) < tol and abs(x1 - length - block) < tol
        ):
            clamp.append(tag)
    volumes = [t for _, t in model.getEntities(3)]
    model.setPhysicalName(3, model.addPhysicalGroup(3, volumes), "blocks")
    model.setPhysicalName(2, model.addPhysicalGroup(2, plates), "plate")
    model.setPhysicalName(2, model.addPhysicalGroup(2, clamp), "clamp")
