"""Straight cantilever beam along b1 from O, meshed with 2-node line cells.

``build(model, length, n_elements)``: points O = (0, 0, 0) and (L, 0, 0), one
curve with ``n_elements`` equal cells.  Physical groups: curve "boom", point
"clamp" (at O) and point "tip".
"""


def build(model, length=150.0, n_elements=40):
    geo = model.geo
    root = geo.addPoint(0.0, 0.0, 0.0)
    tip = geo.addPoint(length, 0.0, 0.0)
    line = geo.addLine(root, tip)
    geo.synchronize()
    model.mesh.setTransfiniteCurve(line, n_elements + 1)
    model.setPhysicalName(1, model.addPhysicalGroup(1, [line]), "boom")
    model.setPhysicalName(0, model.addPhysicalGroup(0, [root]), "clamp")
    model.setPhysicalName(0, model.addPhysicalGroup(0, [tip]), "tip")
