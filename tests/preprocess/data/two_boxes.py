"""Two disjoint boxes; only the first touches the plane x = 0 ("clamp")."""


def build(model, connected=False):
    occ = model.occ
    a = occ.addBox(0, 0, 0, 0.2, 0.05, 0.05)
    b = occ.addBox(0.2 if connected else 0.3, 0, 0, 0.2, 0.05, 0.05)
    if connected:
        occ.fragment([(3, a)], [(3, b)])
    occ.synchronize()
    vols = [t for _, t in model.getEntities(3)]
    model.setPhysicalName(3, model.addPhysicalGroup(3, vols), "body")
    clamp = [
        t
        for _, t in model.getEntities(2)
        if abs(model.getBoundingBox(2, t)[0]) < 1e-6 and abs(model.getBoundingBox(2, t)[3]) < 1e-6
    ]
    model.setPhysicalName(2, model.addPhysicalGroup(2, clamp), "clamp")
