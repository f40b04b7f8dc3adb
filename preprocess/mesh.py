"""Mesh stage: geometry (gmsh script, .geo, CAD or .msh) → gmsh mesh → DOLFINx mesh.

The gmsh model is built in memory, physical groups are completed from the
spec's selectors when the source has none, the mesh is generated (element
type and size from the spec) and handed to DOLFINx with its cell and facet
tags and the names of the physical groups.
"""

from __future__ import annotations

import runpy
import sys
from dataclasses import dataclass, field

import gmsh
import numpy as np

from dynamics.errors import InputError

from .spec import SURFACE_ALGORITHMS, ClampSelector, MeshSpec, mesh_resolution

__all__ = [
    "MeshGenerationError",
    "MeshedBody",
    "load_geometry_source",
    "build_gmsh_model",
    "mesh_body",
    "smallest_feature",
    "CAD_SUFFIXES",
    "SCRIPT_SUFFIXES",
]

CAD_SUFFIXES = (".step", ".stp", ".iges", ".igs", ".brep")
SCRIPT_SUFFIXES = (".py", ".geo")
MSH_SUFFIXES = (".msh",)


@dataclass
class MeshedBody:
    """A DOLFINx mesh with named physical groups.

    Attributes
    ----------
    mesh : dolfinx.mesh.Mesh
    cell_tags, facet_tags : dolfinx.mesh.MeshTags
    volume_groups : dict of str to int
        Physical volume group name → tag.
    surface_groups : dict of str to int
        Physical surface group name → tag.
    n_gmsh_nodes : int
    stats : dict
    """

    mesh: object
    cell_tags: object
    facet_tags: object
    volume_groups: dict[str, int]
    surface_groups: dict[str, int]
    n_gmsh_nodes: int
    stats: dict = field(default_factory=dict)


def _physical_names(dim: int) -> dict[str, int]:
    names = {}
    for d, tag in gmsh.model.getPhysicalGroups(dim):
        name = gmsh.model.getPhysicalName(d, tag) or f"{'volume' if dim == 3 else 'surface'}_{tag}"
        names[name] = tag
    return names


def _select_surfaces(selector: ClampSelector) -> list[int]:
    """Surface tags matched by a geometric selector (bounding boxes from gmsh)."""
    surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
    tol = selector.tolerance
    chosen: list[int] = []
    if selector.surfaces is not None:
        missing = sorted(set(selector.surfaces) - set(surfaces))
        if missing:
            raise InputError(
                f"clamp selector: surfaces {missing} do not exist; the geometry has surfaces "
                f"{surfaces[:20]}{' ...' if len(surfaces) > 20 else ''} "
                "(list them with `python -m preprocess inspect FILE`)"
            )
        return list(selector.surfaces)
    for tag in surfaces:
        box = np.array(gmsh.model.getBoundingBox(2, tag))
        lo, hi = box[:3], box[3:]
        if selector.box is not None:
            blo, bhi = np.asarray(selector.box[:3]), np.asarray(selector.box[3:])
            if np.all(lo >= blo - tol) and np.all(hi <= bhi + tol):
                chosen.append(tag)
        elif selector.plane is not None:
            normal, point = selector.plane
            corners = np.array(
                [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
            )
            dist = (corners - point) @ normal
            if np.all(np.abs(dist) <= tol):
                chosen.append(tag)
    if selector.nearest is not None:
        best, best_d = None, np.inf
        for tag in surfaces:
            closest = gmsh.model.getClosestPoint(2, tag, list(selector.nearest))[0]
            d = float(np.linalg.norm(np.asarray(closest) - selector.nearest))
            if d < best_d:
                best, best_d = tag, d
        chosen = [best] if best is not None else []
    if not chosen:
        raise InputError(
            f"clamp selector {selector.describe()} matches no surface of the geometry; "
            "list the surfaces and their bounding boxes with `python -m preprocess inspect FILE` "
            "and adjust the selector (or its tolerance)"
        )
    return chosen


def load_geometry_source(spec: MeshSpec) -> None:
    """Load or build the spec's geometry (script, .geo, CAD, .msh) into the gmsh session.

    Raises
    ------
    InputError
        Missing file, a script without ``build(model, **parameters)``, a file gmsh
        cannot read, or an unsupported type.
    """
    source = spec.source
    suffix = source.suffix.lower()
    if not source.is_file():
        raise InputError(f"geometry source {str(source)!r} does not exist")
    if suffix == ".py":
        namespace = runpy.run_path(str(source))
        build = namespace.get("build")
        if not callable(build):
            raise InputError(
                f"{source}: a gmsh geometry script must define `build(model, **parameters)` "
                "that adds the geometry and its physical groups to the gmsh model"
            )
        gmsh.model.add(source.stem)
        try:
            build(gmsh.model, **spec.parameters)
        except TypeError as exc:
            raise InputError(f"{source}: build() rejected the spec's parameters: {exc}") from exc
    elif suffix in (".geo", *MSH_SUFFIXES):
        try:
            gmsh.open(str(source))
        except Exception as exc:
            raise InputError(f"{source}: gmsh could not read it ({exc})") from exc
    elif suffix in CAD_SUFFIXES:
        gmsh.model.add(source.stem)
        try:
            gmsh.model.occ.importShapes(str(source))
            gmsh.model.occ.synchronize()
        except Exception as exc:
            raise InputError(
                f"{source}: not a readable {suffix[1:].upper()} file ({exc}); "
                "export the part as STEP, IGES or BREP"
            ) from exc
    else:
        raise InputError(
            f"{source}: unsupported geometry type {suffix!r}; use a gmsh script (.py, .geo), "
            f"CAD ({', '.join(CAD_SUFFIXES)}) or a mesh (.msh)"
        )


def build_gmsh_model(spec: MeshSpec, clamp: ClampSelector) -> None:
    """Load or build the geometry in the current gmsh session and ensure physical groups.

    After this call the gmsh model has at least one physical volume group and a
    physical surface group named ``clamp.group``.
    """
    load_geometry_source(spec)
    source = spec.source
    volumes = gmsh.model.getEntities(3)
    if not volumes:
        surfaces = gmsh.model.getEntities(2)
        kind = "surfaces only (an open shell or a 2D mesh)" if surfaces else "no geometry"
        raise InputError(
            f"{source}: the geometry has no volumes — it has {kind}. A solid model needs closed "
            "volumes; for shells use the shell element family (spec [groups]) instead"
        )
    if not gmsh.model.getPhysicalGroups(3):
        tag = gmsh.model.addPhysicalGroup(3, [t for _, t in volumes])
        gmsh.model.setPhysicalName(3, tag, "body")
    if clamp.group not in _physical_names(2):
        if clamp.has_geometric_selector():
            tags = _select_surfaces(clamp)
            tag = gmsh.model.addPhysicalGroup(2, tags)
            gmsh.model.setPhysicalName(2, tag, clamp.group)
        else:
            have = sorted(_physical_names(2))
            raise InputError(
                f"{source}: no physical surface group named {clamp.group!r} (the clamp); "
                f"surface groups present: {have or 'none'}. Name the clamped faces in the "
                "geometry, or give a geometric selector in [clamp] (plane, box, nearest or "
                "surfaces)"
            )


class MeshGenerationError(InputError):
    """gmsh could not mesh the geometry with the spec's settings."""

    def __init__(self, spec: MeshSpec, exc: Exception):
        self.gmsh_message = str(exc)
        how = mesh_resolution(spec)
        algorithm = spec.surface_algorithm or "frontal-delaunay (gmsh's default)"
        hint = (
            'try [mesh] surface_algorithm = "meshadapt", or a slightly different element size'
            if spec.surface_algorithm != "meshadapt"
            else "try a slightly different element size"
        )
        super().__init__(
            f"{spec.source}: gmsh could not mesh the geometry at {how} with the "
            f"{algorithm} surface algorithm: {exc}; {hint}"
        )


def _keep_only_clamp_surface_group(clamp_group: str, keep: tuple[str, ...] = ()) -> None:
    """Drop surface groups other than the clamp (and ``keep``), and every point and
    curve group: DOLFINx 0.5 facet tags cannot hold overlapping groups, its gmsh import
    fails on 0-D/1-D groups beside the volume (a mixed body's beams and masses), and the
    solid pipeline needs only the clamp (a mixed body also its coupling faces)."""
    wanted = {clamp_group, *keep}
    others = [(2, tag) for name, tag in _physical_names(2).items() if name not in wanted]
    others += [(d, t) for d, t in gmsh.model.getPhysicalGroups() if d in (0, 1)]
    if others:
        gmsh.model.removePhysicalGroups(others)


def smallest_feature() -> float:
    """Length of the shortest curve of the current gmsh geometry [length]."""
    lengths = []
    for _, tag in gmsh.model.getEntities(1):
        try:
            lengths.append(float(gmsh.model.occ.getMass(1, tag)))
        except Exception:  # built-in kernel: use the bounding-box diagonal
            b = np.array(gmsh.model.getBoundingBox(1, tag))
            lengths.append(float(np.linalg.norm(b[3:] - b[:3])))
    lengths = [x for x in lengths if x > 0]
    if not lengths:
        raise InputError("elements_per_feature: the geometry has no curves to measure")
    return min(lengths)


def _generate(spec: MeshSpec) -> None:
    """Generate the 3-D mesh unless the source already holds one.

    ``element = "hex"``: a script that builds a structured (transfinite,
    recombined) mesh gets exactly its hexahedra; only if plain meshing leaves
    other cell types is the mesh regenerated with gmsh's all-hex subdivision
    (which splits every cell, so the element count grows 8×... for tets 4×).
    """
    if gmsh.model.mesh.getNodes()[0].size and gmsh.model.getDimension() == 3:
        _, etags, _ = gmsh.model.mesh.getElements(3)
        if any(len(t) for t in etags):
            return  # an existing mesh (.msh)
    size = spec.size
    if spec.elements_per_feature is not None:
        size = smallest_feature() / spec.elements_per_feature
    if size is not None:
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size / 4)
    algorithm = gmsh.option.getNumber("Mesh.Algorithm")  # the script's or gmsh's default
    if spec.surface_algorithm is not None:
        gmsh.option.setNumber("Mesh.Algorithm", SURFACE_ALGORITHMS[spec.surface_algorithm])
    try:
        gmsh.model.mesh.generate(3)
        if spec.element == "hex":
            etypes, _, _ = gmsh.model.mesh.getElements(3)
            names = {gmsh.model.mesh.getElementProperties(t)[0].split()[0] for t in etypes}
            if names != {"Hexahedron"}:
                gmsh.model.mesh.clear()
                gmsh.option.setNumber("Mesh.RecombineAll", 1)
                gmsh.option.setNumber("Mesh.Recombine3DAll", 1)
                gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 2)
                gmsh.model.mesh.generate(3)
    except Exception as exc:  # gmsh raises plain Exceptions ("PLC Error: …")
        raise MeshGenerationError(spec, exc) from exc
    finally:
        gmsh.option.setNumber("Mesh.Algorithm", algorithm)


def mesh_body(
    spec: MeshSpec, clamp: ClampSelector, *, comm=None, keep_surface_groups: tuple[str, ...] = ()
) -> MeshedBody:
    """Run the mesh stage and return the DOLFINx mesh with its tags.

    ``keep_surface_groups``: physical surface groups kept besides the clamp (the
    coupling faces of a mixed body, :mod:`preprocess.mixed`); they must not overlap.

    Raises
    ------
    InputError
        On unreadable geometry, missing groups, no 3-D cells, mixed cell types.
    """
    from mpi4py import MPI

    from .solid import fem

    comm = comm or MPI.COMM_WORLD
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.Verbosity", 1)
    try:
        gmsh.clear()
        if comm.rank == 0:
            build_gmsh_model(spec, clamp)
            _keep_only_clamp_surface_group(clamp.group, tuple(keep_surface_groups))
            _generate(spec)
            etypes, etags, _ = gmsh.model.mesh.getElements(3)
            n_cells = sum(len(t) for t in etags)
            if n_cells == 0:
                raise InputError(
                    f"{spec.source}: the mesh has no 3D cells; a solid model needs tetrahedra "
                    "or hexahedra (is this a 2D mesh?)"
                )
            kinds = {gmsh.model.mesh.getElementProperties(t)[0].split()[0] for t in etypes}
            if len(kinds) > 1:
                raise InputError(
                    f"{spec.source}: the mesh mixes 3D cell types {sorted(kinds)}; DOLFINx 0.5 "
                    "needs one type — mesh all-tetrahedral or all-hexahedral"
                )
            volume_groups = _physical_names(3)
            surface_groups = _physical_names(2)
            n_nodes = int(gmsh.model.mesh.getNodes()[0].size)
            if spec.elements_per_feature is not None:
                feature = smallest_feature()
                print(
                    f"  mesh size {feature / spec.elements_per_feature:.4g} = smallest feature "
                    f"{feature:.4g} / {spec.elements_per_feature} elements",
                    file=sys.stderr,
                )
        else:
            volume_groups, surface_groups, n_nodes = {}, {}, 0
        volume_groups, surface_groups, n_nodes = comm.bcast(
            (volume_groups, surface_groups, n_nodes), root=0
        )
        mesh, cell_tags, facet_tags = fem.mesh_from_gmsh(gmsh.model, comm)
    finally:
        gmsh.finalize()
    return MeshedBody(mesh, cell_tags, facet_tags, volume_groups, surface_groups, n_nodes)
