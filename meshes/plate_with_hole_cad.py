"""Generate the sample CAD part ``meshes/plate_with_hole.step`` (run once; the STEP is committed).

A 0.30 × 0.10 × 0.008 m plate along b1 with a Ø 0.05 m hole centred at x1 = 0.18 and a
0.03 × 0.016 m rib across its free end — a small, non-beam-like part
with no physical groups: the spec selects the clamp face (plane x1 = 0) geometrically,
exactly as a user would for a part from another CAD system.

    .venv/bin/python meshes/plate_with_hole_cad.py
"""

from pathlib import Path

import gmsh

OUT = Path(__file__).with_name("plate_with_hole.step")


def main() -> None:
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    # the model's numbers are metres: the STEP file then declares mm with mm numbers
    gmsh.option.setString("Geometry.OCCTargetUnit", "M")
    gmsh.model.add("plate_with_hole")
    occ = gmsh.model.occ
    plate = occ.addBox(0.0, -0.05, -0.004, 0.30, 0.10, 0.008)
    rib = occ.addBox(0.27, -0.05, 0.004, 0.03, 0.10, 0.016)
    hole = occ.addCylinder(0.18, 0.0, -0.01, 0.0, 0.0, 0.02, 0.025)
    body, _ = occ.fuse([(3, plate)], [(3, rib)])
    occ.cut(body, [(3, hole)])
    occ.synchronize()
    gmsh.write(str(OUT))
    gmsh.finalize()
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
