"""Flat rectangular cantilever plate in the b1–b2 plane, clamped along x1 = 0.

``build(model, length, width, n_length, n_width, quads)``: the rectangle
[0, L] × [−W/2, W/2] at x3 = 0, structured (transfinite) with ``n_length`` ×
``n_width`` cells, quadrangles when ``quads`` (else triangles).  Physical groups:
surface "plate", curve "clamp" (the edge x1 = 0, along b2 through O) and point
"corner" at (L, W/2, 0).
"""


def build(model, length=72.0, width=48.0, n_length=12, n_width=8, quads=True):
    occ = model.occ
    surface = occ.addRectangle(0.0, -width / 2, 0.0, length, width)
    occ.synchronize()
    clamp, corner = [], []
    for _, tag in model.getEntities(1):
        box = model.getBoundingBox(1, tag)
        horizontal = abs(box[4] - box[1]) < 1e-5 * width
        model.mesh.setTransfiniteCurve(tag, (n_length if horizontal else n_width) + 1)
        if abs(box[0]) < 1e-5 * length and abs(box[3]) < 1e-5 * length:
            clamp.append(tag)
    for _, tag in model.getEntities(0):
        box = model.getBoundingBox(0, tag)
        if abs(box[0] - length) < 1e-5 * length and abs(box[1] - width / 2) < 1e-5 * width:
            corner.append(tag)
    model.mesh.setTransfiniteSurface(surface)
    if quads:
        model.mesh.setRecombine(2, surface)
    model.setPhysicalName(2, model.addPhysicalGroup(2, [surface]), "plate")
    model.setPhysicalName(1, model.addPhysicalGroup(1, clamp), "clamp")
    model.setPhysicalName(0, model.addPhysicalGroup(0, corner), "corner")
