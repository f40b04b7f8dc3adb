"""Small CAD parts for the CAD tests, made with gmsh's OpenCASCADE kernel (numbers in
metres) and written as STEP (declaring mm, numbers converted) or BREP (no unit)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["write_part", "write_iges"]


def write_part(path: Path, build) -> Path:
    """Run ``build(occ)`` in a fresh gmsh model and write it to ``path`` (.step or .brep)."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        gmsh.option.setString("Geometry.OCCTargetUnit", "M")  # the numbers are metres
        gmsh.model.add("part")
        build(gmsh.model.occ)
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return path


def write_iges(path: Path, parameter_record: str, entity_type: int, unit_flag: int = 2) -> Path:
    """A one-entity IGES 5.3 file (gmsh 4.8 writes no IGES): global section with units
    flag ``unit_flag`` (2: mm), one directory entry and its parameter record."""

    def line(text: str, section: str, n: int) -> str:
        return f"{text:<72}{section}{n:>7}\n"

    unit_name = {1: "2HIN", 2: "2HMM", 6: "1HM"}[unit_flag]
    glob = (
        "1H,,1H;,4Hpart,8Hpart.igs,4Hgmsh,4Hgmsh,32,38,6,308,15,4Hpart,1.,"
        f"{unit_flag},{unit_name},1,1.,15H20261218.000000,1E-07,100.,2Hme,2Hme,11,0,"
        "15H20261218.000000;"
    )
    glines = [glob[i : i + 72] for i in range(0, len(glob), 72)]
    text = line("flexbody test part", "S", 1)
    text += "".join(line(g, "G", i + 1) for i, g in enumerate(glines))
    d1 = f"{entity_type:>8}{1:>8}" + f"{0:>8}" * 6 + f"{'00000000':>8}"
    d2 = f"{entity_type:>8}{0:>8}{0:>8}{1:>8}{0:>8}" + " " * 24 + f"{0:>8}"
    text += line(d1, "D", 1) + line(d2, "D", 2)
    text += f"{parameter_record:<64}{1:>8}P{1:>7}\n"
    text += line(f"S{1:>7}G{len(glines):>7}D{2:>7}P{1:>7}", "T", 1)
    path.write_text(text)
    return path
