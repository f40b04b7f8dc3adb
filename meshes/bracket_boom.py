"""A solid bracket (block) with a boom: the boom as a beam (``boom = "beam"``) or as a solid.

``build(model, boom, length, width, height, block, n_boom)``: the block
[−block, 0] × [−block/2, block/2]², clamped on its back face x1 = −block (surface
"clamp"); the boom runs along b1 from the block's front face, section width (b2) ×
height (b3).  The front face is split so that the boom's footprint
[−width/2, width/2] × [−height/2, height/2] is its own surface ("root_face").

- ``boom = "beam"``: the boom is the curve (0,0,0)–(length,0,0) (group "boom",
  ``n_boom`` elements), its root point "boom_root"; volume group "bracket".
  Element sizes: ``boom_size`` at the boom and its footprint, ``block_size`` elsewhere.
- ``boom = "solid"``: the boom is a box fragmented with the block (shared footprint),
  volume groups "bracket" and "boom".
"""


def build(
    model,
    boom="beam",
    length=0.6,
    width=0.02,
    height=0.03,
    block=0.1,
    n_boom=30,
    boom_size=0.01,
    block_size=0.03,
):
    occ = model.occ
    b = block
    bracket = occ.addBox(-b, -b / 2, -b / 2, b, b, b)
    if boom == "solid":
        tools = [(3, occ.addBox(0.0, -width / 2, -height / 2, length, width, height))]
    else:
        corners = [(0.0, y, z) for y, z in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        pts = [occ.addPoint(x, y * width / 2, z * height / 2) for x, y, z in corners]
        loop = occ.addCurveLoop([occ.addLine(pts[i], pts[(i + 1) % 4]) for i in range(4)])
        tools = [(2, occ.addPlaneSurface([loop]))]
    occ.fragment([(3, bracket)], tools)
    if boom == "beam":
        root, tip = occ.addPoint(0.0, 0.0, 0.0), occ.addPoint(length, 0.0, 0.0)
        line = occ.addLine(root, tip)
    occ.synchronize()
    tol = 1e-5 * b
    volumes = {"bracket": [], "boom": []}
    for _, tag in model.getEntities(3):
        box = model.getBoundingBox(3, tag)
        volumes["boom" if box[0] > -tol else "bracket"].append(tag)
    clamp, root_face = [], []
    for _, tag in model.getEntities(2):
        x0, y0, z0, x1, y1, z1 = model.getBoundingBox(2, tag)
        if abs(x0 + b) < tol and abs(x1 + b) < tol:
            clamp.append(tag)
        elif abs(x0) < tol and abs(x1) < tol and y1 - y0 < width * 1.001:
            root_face.append(tag)
    for _, tag in model.getEntities(0):
        x = model.getBoundingBox(0, tag)[0]
        model.mesh.setSize([(0, tag)], boom_size if x > -tol else block_size)
    for name, tags in volumes.items():
        if tags:
            model.setPhysicalName(3, model.addPhysicalGroup(3, tags), name)
    model.setPhysicalName(2, model.addPhysicalGroup(2, clamp), "clamp")
    model.setPhysicalName(2, model.addPhysicalGroup(2, root_face), "root_face")
    if boom == "beam":
        model.mesh.setTransfiniteCurve(line, n_boom + 1)
        model.setPhysicalName(1, model.addPhysicalGroup(1, [line]), "boom")
        model.setPhysicalName(0, model.addPhysicalGroup(0, [root]), "boom_root")
