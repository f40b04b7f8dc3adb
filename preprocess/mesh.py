"""Mesh stage: geometry (gmsh script, .geo, CAD or .msh) → gmsh mesh → DOLFINx mesh.

The gmsh model is built in memory (CAD converted to the model's length unit,
touching solids bonded or refused), physical groups are completed from the spec's
selectors when the source has none (checked against the part's bounding box), the
mesh is generated (element type and size from the spec, its cell count estimated
first) and checked against the CAD (volume per solid), partial-face clamps mark
mesh facets, and the mesh is handed to DOLFINx placed in the body frame B.
docs/cad.md walks through it.
"""

from __future__ import annotations

import contextlib
import inspect
import os
import re
import runpy
import sys
import tempfile
import time
from dataclasses import dataclass, field

import gmsh
import numpy as np

from dynamics.errors import InputError

from . import cad
from .cad import CAD_SUFFIXES
from .spec import SURFACE_ALGORITHMS, ClampSelector, MeshSpec, mesh_resolution

__all__ = [
    "CAD_SUFFIXES",
    "MSH_SUFFIXES",
    "SCRIPT_SUFFIXES",
    "GeometryReport",
    "GmshSession",
    "MeshGenerationError",
    "MeshedBody",
    "build_gmsh_model",
    "estimate_cells",
    "generate_mesh",
    "keep_only_clamp_surface_group",
    "load_geometry_source",
    "mesh_attributes",
    "mesh_body",
    "physical_names",
    "smallest_feature",
    "to_dolfinx",
]

SCRIPT_SUFFIXES = (".py", ".geo")
MSH_SUFFIXES = (".msh",)
#: Tetrahedra per h³ of volume that gmsh makes at Mesh.MeshSizeMax = h: measured 5.8
#: (fitting at 2 mm, plate at 6 mm), 6.9 (bracket at 8 mm); more (8.6–12) where h
#: exceeds a wall's thickness, so the estimate is a floor.
CELLS_PER_SIZE_CUBED = 6.0
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


class GmshSession:
    """The one way this package opens gmsh: a context manager.

    ``with GmshSession():`` initializes gmsh without the user's configuration files,
    silences its terminal output (errors still raise) and finalizes on exit.
    :meth:`restart` starts afresh (after a failed generation gmsh 4.8 silently
    makes no more cells).
    """

    def __init__(self) -> None:
        self.active = False

    def start(self) -> GmshSession:
        if not self.active:
            gmsh.initialize(readConfigFiles=False)
            self.active = True
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.option.setNumber("General.Verbosity", 1)
        return self

    def close(self) -> None:
        if self.active:
            self.active = False
            gmsh.finalize()

    def restart(self) -> None:
        self.close()
        self.start()

    def __enter__(self) -> GmshSession:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class GeometryReport:
    """Facts about the geometry gmsh holds, in the model's length unit, CAD frame.

    Attributes
    ----------
    unit_note : str
        Which length unit the file's numbers were read in and why.
    bounding_box : (6,) array
        xmin, ymin, zmin, xmax, ymax, zmax of the whole part.
    volumes, centroids : dict of int to float / (3,) array
        CAD (OpenCASCADE) volume and centroid per volume entity; empty where the
        geometry is not OpenCASCADE's.
    volume_groups : dict of int to str
        Volume entity → its physical group.
    notes : list of str
        What was done to the geometry (fused solids, ignored slivers, ...).
    """

    unit_note: str
    bounding_box: np.ndarray
    volumes: dict[int, float] = field(default_factory=dict)
    centroids: dict[int, np.ndarray] = field(default_factory=dict)
    volume_groups: dict[int, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def diagonal(self) -> float:
        b = self.bounding_box
        return float(np.linalg.norm(b[3:] - b[:3]))


@dataclass
class MeshedBody:
    """A DOLFINx mesh with named physical groups.

    Attributes
    ----------
    mesh : dolfinx.mesh.Mesh
        Coordinates in the body frame B.
    cell_tags, facet_tags : dolfinx.mesh.MeshTags
    volume_groups : dict of str to int
        Physical volume group name → tag.
    surface_groups : dict of str to int
        Physical surface group name → tag.
    n_gmsh_nodes : int
    stats : dict
        What :func:`mesh_attributes` stores in the model: unit, bounding box,
        placement, clamped area, CAD and mesh volumes per group.
    """

    mesh: object
    cell_tags: object
    facet_tags: object
    volume_groups: dict[str, int]
    surface_groups: dict[str, int]
    n_gmsh_nodes: int
    stats: dict = field(default_factory=dict)


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _plain(text: str) -> str:
    """Text without ANSI colour codes, whitespace runs collapsed."""
    return " ".join(_ANSI.sub("", text).split())


@contextlib.contextmanager
def _native_output_captured():
    """Collect what OpenCASCADE writes straight to the process's stdout/stderr (ANSI-
    coloured transfer statistics and exceptions, past gmsh's logger); yields a list
    that receives the plain text on exit."""
    sys.stdout.flush()
    sys.stderr.flush()
    captured: list[str] = []
    with tempfile.TemporaryFile() as sink:
        saved = [os.dup(1), os.dup(2)]
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield captured
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            captured.append(_plain(sink.read().decode(errors="replace")))


def physical_names(dim: int) -> dict[str, int]:
    """Physical group name → tag for dimension ``dim`` of the current gmsh model."""
    names = {}
    for d, tag in gmsh.model.getPhysicalGroups(dim):
        name = gmsh.model.getPhysicalName(d, tag) or f"{'volume' if dim == 3 else 'surface'}_{tag}"
        names[name] = tag
    return names


def _face_triangles(faces) -> dict[int, np.ndarray]:
    """Corner coordinates (t, 3, 3) of the mesh triangles of each face."""
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    lookup = np.zeros(int(node_tags.max()) + 1, dtype=np.int64)
    lookup[node_tags.astype(np.int64)] = np.arange(node_tags.size)
    xyz = coords.reshape(-1, 3)
    out = {}
    for face in faces:
        corners = []
        types, _, nodes = gmsh.model.mesh.getElements(2, face)
        for etype, enodes in zip(types, nodes, strict=True):
            n = gmsh.model.mesh.getElementProperties(etype)[3]
            per = np.asarray(enodes, dtype=np.int64).reshape(-1, n)[:, :3]
            corners.append(xyz[lookup[per]])
        out[face] = np.concatenate(corners) if corners else np.zeros((0, 3, 3))
    return out


def _nearest_faces(point: np.ndarray, diagonal: float) -> list[tuple[float, int]]:
    """(distance, face) for every face, nearest first, measured to the bounded face.

    gmsh's closest point projects on each face's unbounded surface (a point beyond a
    box's end is "on" every side face's plane), so the faces are measured through a
    provisional surface mesh (size 1/40 of the diagonal, removed afterwards): exact
    point–triangle distances, the chordal error of curved faces included (≤ h²/8R).
    """
    surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
    saved = gmsh.option.getNumber("Mesh.MeshSizeMax")
    gmsh.option.setNumber("Mesh.MeshSizeMax", diagonal / 40)
    try:
        gmsh.model.mesh.generate(2)
        triangles = _face_triangles(surfaces)
    except Exception as exc:  # gmsh's plain Exceptions ("PLC Error: …")
        raise InputError(
            f"clamp selector nearest({point.tolist()}): gmsh could not mesh the faces to "
            f"measure their distances ({_plain(str(exc))}); use [clamp] surfaces = [..] "
            "with the face numbers `python -m preprocess inspect FILE` lists"
        ) from exc
    finally:
        gmsh.model.mesh.clear()
        gmsh.option.setNumber("Mesh.MeshSizeMax", saved)
    out = []
    for face, corners in triangles.items():
        if corners.size:
            out.append((float(cad.point_triangle_distances(point, corners).min()), face))
    return sorted(out)


def _select_surfaces(selector: ClampSelector, geometry: GeometryReport) -> list[int]:
    """Surface tags matched by a geometric selector (bounding boxes from gmsh)."""
    surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
    tol = selector.tolerance_for(geometry.diagonal)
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
        ranked = _nearest_faces(selector.nearest, geometry.diagonal)
        listing = ", ".join(f"face {f} at {d:.4g}" for d, f in ranked[:3])
        if not ranked or ranked[0][0] > tol:
            raise InputError(
                f"clamp selector {selector.describe()}: the nearest face is farther than the "
                f"tolerance {tol:.3g} (nearest: {listing}; the part's bounding box is "
                f"{cad.format_box(geometry.bounding_box)}); move the point onto the face to "
                "clamp, or raise [clamp] tolerance"
            )
        near = [f for d, f in ranked if d <= tol]
        if len(near) > 1:
            raise InputError(
                f"clamp selector {selector.describe()}: the point lies within the tolerance "
                f"{tol:.3g} of several faces ({listing}), on their common edge; move it into "
                "the face to clamp, or use [clamp] surfaces = [..]"
            )
        chosen = near
    if not chosen:
        raise InputError(
            f"clamp selector {selector.describe()} matches no surface of the geometry; "
            "list the surfaces and their bounding boxes with `python -m preprocess inspect FILE` "
            "and adjust the selector (or its tolerance)"
        )
    return chosen


def _check_selector_inside(selector: ClampSelector, geometry: GeometryReport, unit: str) -> None:
    """Refuse a selector that lies outside the part's bounding box (a unit mix-up)."""
    box = geometry.bounding_box
    tol = max(selector.tolerance_for(geometry.diagonal), 1e-9 * geometry.diagonal)
    lo, hi = box[:3] - tol, box[3:] + tol
    outside, selector_box = None, None
    if selector.box is not None:
        sel = np.asarray(selector.box, dtype=float)
        selector_box = sel
        outside = bool(np.any(sel[3:] < lo) or np.any(sel[:3] > hi))
    elif selector.plane is not None:
        normal, point = selector.plane
        corners = np.array([[x, y, z] for x in box[0::3] for y in box[1::3] for z in box[2::3]])
        dist = (corners - point) @ normal
        outside = bool(dist.min() > tol or dist.max() < -tol)
    # nearest: refused by its distance to the faces (_select_surfaces), which names them
    if not outside and selector.region is not None:
        selector_box = selector.region.bounding_box()
        outside = bool(np.any(selector_box[3:] < lo) or np.any(selector_box[:3] > hi))
        what = selector.region.describe()
    else:
        what = f"selector {selector.describe()}"
    if outside:
        own = f" (its box {cad.format_box(selector_box, unit)})" if selector_box is not None else ""
        raise InputError(
            f"clamp {what}{own} matches no surface: it lies outside the part's bounding box "
            f"{cad.format_box(box, unit)} ({geometry.unit_note}); is the selector in another "
            "unit? `python -m preprocess inspect FILE` lists the faces in the model's unit"
        )


def _check_script_parameters(source, build, parameters: dict) -> None:
    """Refuse parameters ``build()`` does not take, and counts (a positive integer
    default in its signature) that are not integers ≥ 1."""
    params = list(inspect.signature(build).parameters.values())[1:]
    if not any(p.kind is p.VAR_KEYWORD for p in params):
        names = {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
        unknown = sorted(set(parameters) - names)
        if unknown:
            raise InputError(
                f"{source}: build() takes no parameter(s) {unknown}; its parameters are "
                f"{sorted(names)} ([geometry] parameters)"
            )
    for p in params:
        default = p.default
        if p.name not in parameters or isinstance(default, bool) or not isinstance(default, int):
            continue
        value = parameters[p.name]
        if default >= 1 and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise InputError(
                f"{source}: [geometry] parameters {p.name} = {value!r}; build() counts with it "
                f"(its default is {default}), so it must be an integer ≥ 1"
            )


def _prime_occ_units() -> None:
    """gmsh 4.8 sets ``Geometry.OCCTargetUnit`` before it makes its first IGES reader,
    when OpenCASCADE's unit table does not exist yet ("Could not set OpenCASCADE
    target unit"); reading any STEP file first (here an empty one, which fails)
    creates the table. Done in a throwaway model."""
    current = gmsh.model.getCurrent()
    with tempfile.TemporaryDirectory() as folder:
        empty = os.path.join(folder, "empty.step")
        open(empty, "w").close()
        gmsh.model.add("flexbody-unit-table")
        try:
            with _native_output_captured():
                gmsh.model.occ.importShapes(empty)
        except Exception:
            pass  # expected: the empty file holds nothing
        finally:
            gmsh.model.remove()
            gmsh.model.setCurrent(current)


def _import_cad(spec: MeshSpec) -> str:
    """Import a STEP/IGES/BREP file in the model's length unit; returns the unit note."""
    source = spec.source
    suffix = source.suffix.lower()
    kind = suffix[1:].upper()
    target = spec.length_unit
    declared = None if suffix == ".brep" else cad.declared_length_unit(source)
    # OpenCASCADE keeps this setting process-wide: always set it
    gmsh.option.setString("Geometry.OCCTargetUnit", cad.OCC_UNIT_NAMES[target])
    gmsh.model.add(source.stem)
    if suffix in (".iges", ".igs"):
        _prime_occ_units()
    error = None
    try:
        with _native_output_captured() as chatter:
            gmsh.model.occ.importShapes(str(source))
            gmsh.model.occ.synchronize()
    except Exception as exc:  # gmsh raises plain Exceptions with OCC's words
        error = exc
    if error is not None or not gmsh.model.getEntities():
        why = _plain(str(error)) if error is not None else "no shapes in it"
        said = chatter[0] if chatter else ""
        detail = f"; OpenCASCADE said: {said[-300:]}" if said and said not in why else ""
        raise InputError(
            f"{source}: OpenCASCADE could not read this {kind} file ({why}{detail}); "
            "re-export the part from its CAD system (STEP AP214/AP242 is read most reliably) "
            "and check it with `python -m preprocess inspect FILE`"
        ) from error
    if suffix == ".brep":
        if spec.scale is not None:
            factor, note = spec.scale, f"scale {spec.scale:g} {target} per BREP number (spec)"
        else:
            unit = spec.unit or target
            factor = cad.LENGTH_UNITS[unit] / cad.LENGTH_UNITS[target]
            note = (
                f"{unit} (spec's [geometry] unit)"
                if spec.unit
                else f"{target} (BREP files declare no unit; set [geometry] unit if not)"
            )
    elif spec.unit is None and spec.scale is None:
        factor = 1.0
        note = (
            f"{declared} (declared in the {kind} header)"
            if declared
            else f"as OpenCASCADE converted it (the {kind} header's unit was not recognised)"
        )
    else:
        if declared is None:
            raise InputError(
                f"{source}: the {kind} header's length unit is not recognised, so [geometry] "
                "unit or scale cannot be applied to the file's numbers; drop it to use "
                "OpenCASCADE's conversion, or export the part with a standard unit"
            )
        if spec.unit is not None:
            factor = cad.LENGTH_UNITS[spec.unit] / cad.LENGTH_UNITS[declared]
            note = f"{spec.unit} (spec's [geometry] unit; the {kind} header declares {declared})"
        else:
            factor = spec.scale * cad.LENGTH_UNITS[target] / cad.LENGTH_UNITS[declared]
            note = (
                f"scale {spec.scale:g} {target} per file number (spec; the {kind} header "
                f"declares {declared})"
            )
    if factor != 1.0:
        top = max(d for d, _ in gmsh.model.occ.getEntities())
        gmsh.model.occ.dilate(gmsh.model.occ.getEntities(top), 0, 0, 0, factor, factor, factor)
        gmsh.model.occ.synchronize()
    return f"file numbers in {note}, model unit {target}"


def load_geometry_source(spec: MeshSpec) -> str:
    """Load or build the spec's geometry (script, .geo, CAD, .msh) into the gmsh session.

    Returns
    -------
    str
        The unit note: in which length unit the numbers were read, and why.

    Raises
    ------
    InputError
        Missing file, a script without ``build(model, **parameters)`` or with
        parameters it does not take, a file gmsh cannot read, or an unsupported type.
    """
    source = spec.source
    suffix = source.suffix.lower()
    if not source.is_file():
        raise InputError(f"geometry source {str(source)!r} does not exist")
    here = f"numbers in the model unit {spec.length_unit} (a {suffix} source)"
    if suffix == ".py":
        namespace = runpy.run_path(str(source))
        build = namespace.get("build")
        if not callable(build):
            raise InputError(
                f"{source}: a gmsh geometry script must define `build(model, **parameters)` "
                "that adds the geometry and its physical groups to the gmsh model"
            )
        _check_script_parameters(source, build, spec.parameters)
        gmsh.model.add(source.stem)
        try:
            build(gmsh.model, **spec.parameters)
        except TypeError as exc:
            raise InputError(f"{source}: build() rejected the spec's parameters: {exc}") from exc
        return here
    if suffix in (".geo", *MSH_SUFFIXES):
        try:
            with _native_output_captured():
                gmsh.open(str(source))
        except Exception as exc:
            raise InputError(f"{source}: gmsh could not read it ({_plain(str(exc))})") from exc
        return here
    if suffix in CAD_SUFFIXES:
        return _import_cad(spec)
    raise InputError(
        f"{source}: unsupported geometry type {suffix!r}; use a gmsh script (.py, .geo), "
        f"CAD ({', '.join(CAD_SUFFIXES)}) or a mesh (.msh)"
    )


def _contacts(volumes: list[tuple[int, int]]) -> tuple[list[tuple[int, int]], list]:
    """Pairs of solids that touch (share boundary after fragmenting) and that overlap.

    Fragments copies of the solids (the originals stay as they are): a face bounding
    pieces of two different solids is a contact; a piece inside two solids an overlap.
    """
    occ = gmsh.model.occ
    copies = occ.copy(volumes)
    pieces, owners = occ.fragment(copies, [])
    occ.synchronize()
    owner_of: dict[int, set[int]] = {}
    for (_, original), parts in zip(volumes, owners, strict=True):
        for _, piece in parts:
            owner_of.setdefault(piece, set()).add(original)
    overlaps = sorted({tuple(sorted(o)) for o in owner_of.values() if len(o) > 1})
    face_owners: dict[int, set[int]] = {}
    for piece, origins in owner_of.items():
        for _, face in gmsh.model.getBoundary([(3, piece)], oriented=False, combined=False):
            face_owners.setdefault(abs(face), set()).update(origins)
    touching = sorted({tuple(sorted(o)) for o in face_owners.values() if len(o) == 2})
    occ.remove(pieces, recursive=True)
    occ.synchronize()
    return [t for t in touching if t not in overlaps], overlaps


def _bond_solids(spec: MeshSpec, notes: list[str]) -> None:
    """``fuse = true``: fragment all solids (conformal, shared faces bonded); otherwise
    refuse touching solids unless ``fuse = false`` says to keep them apart."""
    volumes = gmsh.model.occ.getEntities(3)
    if len(volumes) < 2:
        return
    if spec.fuse:
        gmsh.model.occ.fragment(volumes, [])
        gmsh.model.occ.synchronize()
        n = len(gmsh.model.getEntities(3))
        notes.append(f"fused {len(volumes)} solids into {n} bonded ones (shared faces conformal)")
        return
    touching, overlapping = _contacts(volumes)
    pairs = ", ".join(f"{a}–{b}" for a, b in (touching + overlapping)[:8])
    if (touching or overlapping) and spec.fuse is None:
        raise InputError(
            f"{spec.source}: {len(touching)} pair(s) of solids touch and {len(overlapping)} "
            f"overlap without being bonded (volumes {pairs}); meshed as they are they would be "
            "separate bodies sliding through each other. Set [geometry] fuse = true to bond "
            "them (gmsh fragment), or fuse = false to keep them apart knowingly"
        )
    if touching or overlapping:
        notes.append(f"warning: solids {pairs} touch but are kept unbonded (fuse = false)")


def build_gmsh_model(spec: MeshSpec, clamp: ClampSelector) -> GeometryReport:
    """Load or build the geometry in the current gmsh session and ensure physical groups.

    After this call the gmsh model has at least one physical volume group and (unless
    the clamp is a region over the whole boundary, marked after meshing) a physical
    surface group named ``clamp.group``.

    Returns
    -------
    GeometryReport
    """
    unit_note = load_geometry_source(spec)
    source = spec.source
    notes: list[str] = []
    volumes = gmsh.model.getEntities(3)
    if not volumes:
        surfaces = gmsh.model.getEntities(2)
        kind = "surfaces only (an open shell or a 2D mesh)" if surfaces else "no geometry"
        raise InputError(
            f"{source}: the geometry has no volumes — it has {kind}. A solid model needs closed "
            "volumes; for shells use the shell element family (spec [groups]) instead"
        )
    if source.suffix.lower() in CAD_SUFFIXES:
        _bond_solids(spec, notes)
        volumes = gmsh.model.getEntities(3)
    if not gmsh.model.getPhysicalGroups(3):
        tag = gmsh.model.addPhysicalGroup(3, [t for _, t in volumes])
        gmsh.model.setPhysicalName(3, tag, "body")
    geometry = GeometryReport(
        unit_note, np.array(gmsh.model.getBoundingBox(-1, -1), dtype=float), notes=notes
    )
    for name, ptag in physical_names(3).items():
        for ent in gmsh.model.getEntitiesForPhysicalGroup(3, ptag):
            geometry.volume_groups[int(ent)] = name
    for _, tag in volumes:
        try:
            geometry.volumes[tag] = float(gmsh.model.occ.getMass(3, tag))
            geometry.centroids[tag] = np.array(gmsh.model.occ.getCenterOfMass(3, tag))
        except Exception:  # not an OpenCASCADE entity (built-in kernel, .msh)
            geometry.volumes.clear()
            geometry.centroids.clear()
            break
    have_group = clamp.group in physical_names(2)
    if not have_group and (clamp.has_geometric_selector() or clamp.region is not None):
        _check_selector_inside(clamp, geometry, spec.length_unit)
    if have_group:
        return geometry
    if clamp.has_geometric_selector():
        tags = _select_surfaces(clamp, geometry)
        tag = gmsh.model.addPhysicalGroup(2, tags)
        gmsh.model.setPhysicalName(2, tag, clamp.group)
    elif clamp.region is None:
        have = sorted(physical_names(2))
        raise InputError(
            f"{source}: no physical surface group named {clamp.group!r} (the clamp); "
            f"surface groups present: {have or 'none'}. Name the clamped faces in the "
            "geometry, or give a geometric selector in [clamp] (plane, box, nearest, "
            "surfaces or region)"
        )
    return geometry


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


def keep_only_clamp_surface_group(clamp_group: str) -> None:
    """Drop surface groups other than the clamp: DOLFINx 0.5 facet tags cannot hold
    overlapping groups, and the solid pipeline needs only the clamp."""
    others = [(2, tag) for name, tag in physical_names(2).items() if name != clamp_group]
    if others:
        gmsh.model.removePhysicalGroups(others)


def smallest_feature(tolerance: float = 0.0) -> float:
    """Length of the shortest curve of the current gmsh geometry [length], ignoring
    slivers shorter than ``tolerance`` × the bounding-box diagonal."""
    lengths = []
    for _, tag in gmsh.model.getEntities(1):
        try:
            lengths.append(float(gmsh.model.occ.getMass(1, tag)))
        except Exception:  # built-in kernel: use the bounding-box diagonal
            b = np.array(gmsh.model.getBoundingBox(1, tag))
            lengths.append(float(np.linalg.norm(b[3:] - b[:3])))
    box = np.array(gmsh.model.getBoundingBox(-1, -1))
    floor = tolerance * float(np.linalg.norm(box[3:] - box[:3]))
    kept = [x for x in lengths if x > max(floor, 0.0)]
    if not kept:
        raise InputError("elements_per_feature: the geometry has no curves to measure")
    return min(kept)


def _slivers(tolerance: float) -> tuple[int, float]:
    """How many curves are slivers (shorter than ``tolerance`` × diagonal) and the floor."""
    box = np.array(gmsh.model.getBoundingBox(-1, -1))
    floor = tolerance * float(np.linalg.norm(box[3:] - box[:3]))
    count = 0
    for _, tag in gmsh.model.getEntities(1):
        try:
            if float(gmsh.model.occ.getMass(1, tag)) <= floor:
                count += 1
        except Exception:
            return 0, floor
    return count, floor


def estimate_cells(volume: float, size: float, element: str = "tet") -> int:
    """Cells gmsh makes at element size ``size`` in ``volume`` [length³]:
    :data:`CELLS_PER_SIZE_CUBED` × V / h³ tetrahedra (V / h³ hexahedra)."""
    per = CELLS_PER_SIZE_CUBED if element == "tet" else 1.0
    return int(per * volume / size**3)


def _element_size(spec: MeshSpec, progress: bool) -> float | None:
    size = spec.size
    if spec.elements_per_feature is not None:
        feature = smallest_feature(spec.feature_tolerance)
        size = feature / spec.elements_per_feature
        if progress:
            count, floor = _slivers(spec.feature_tolerance)
            ignored = f"; {count} sliver curve(s) ≤ {floor:.3g} ignored" if count else ""
            _say(
                f"  mesh size {size:.4g} = smallest feature {feature:.4g} / "
                f"{spec.elements_per_feature} elements{ignored}"
            )
    return size


def _check_estimate(spec: MeshSpec, size: float) -> None:
    volume = 0.0
    for _, tag in gmsh.model.getEntities(3):
        try:
            volume += float(gmsh.model.occ.getMass(3, tag))
        except Exception:
            return  # not OpenCASCADE: no volume to estimate from
    estimate = estimate_cells(volume, size, spec.element)
    if estimate > spec.max_cells:
        how = (
            f"elements_per_feature = {spec.elements_per_feature}"
            if spec.elements_per_feature is not None
            else f"size = {size:.4g}"
        )
        raise InputError(
            f"{spec.source}: meshing at element size {size:.4g} ({how}) would make about "
            f"{estimate:,} cells (volume {volume:.4g} / size³ × {CELLS_PER_SIZE_CUBED:g}), "
            f"above [mesh] max_cells = {spec.max_cells:,}; give a larger [mesh] size (or fewer "
            "elements_per_feature), or raise max_cells if the machine can take it"
        )


def generate_mesh(spec: MeshSpec, *, progress: bool = False, report_size: bool = False) -> None:
    """Generate the 3-D mesh unless the source already holds one.

    The element size comes from ``size`` or ``elements_per_feature`` (slivers
    ignored); the cell count is estimated first and refused above ``max_cells``.
    ``element = "hex"``: a script that builds a structured (transfinite,
    recombined) mesh gets exactly its hexahedra; only if plain meshing leaves
    other cell types is the mesh regenerated with gmsh's all-hex subdivision
    (which splits every cell, so the element count grows 8×... for tets 4×).

    Raises
    ------
    MeshGenerationError
        Where gmsh fails (its message, the size, the surface algorithm and a fix).
    InputError
        An estimated cell count above ``spec.max_cells``.
    """
    if gmsh.model.mesh.getNodes()[0].size and gmsh.model.getDimension() == 3:
        _, etags, _ = gmsh.model.mesh.getElements(3)
        if any(len(t) for t in etags):
            return  # an existing mesh (.msh)
    size = _element_size(spec, progress or report_size)
    if size is not None:
        _check_estimate(spec, size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size / 4)
    algorithm = gmsh.option.getNumber("Mesh.Algorithm")  # the script's or gmsh's default
    if spec.surface_algorithm is not None:
        gmsh.option.setNumber("Mesh.Algorithm", SURFACE_ALGORITHMS[spec.surface_algorithm])
    try:
        t0 = time.perf_counter()
        for dim, what in ((1, "curves"), (2, "surfaces"), (3, "volumes")):
            gmsh.model.mesh.generate(dim)
            if progress:
                n = sum(len(t) for t in gmsh.model.mesh.getElements(dim)[1])
                _say(f"  meshed {what}: {n} elements ({time.perf_counter() - t0:.1f} s)")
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


_HEX_TETS = np.array([[0, 1, 2, 6], [0, 2, 3, 6], [0, 3, 7, 6], [0, 7, 4, 6], [0, 4, 5, 6]])
_HEX_TETS = np.vstack([_HEX_TETS, [[0, 5, 1, 6]]])


def _cell_corners() -> dict[int, np.ndarray]:
    """Corner coordinates (c, 4, 3) of each volume entity's cells as tetrahedra
    (hexahedra split into six)."""
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    lookup = np.zeros(int(node_tags.max()) + 1, dtype=np.int64)
    lookup[node_tags.astype(np.int64)] = np.arange(node_tags.size)
    xyz = coords.reshape(-1, 3)
    out = {}
    for _, tag in gmsh.model.getEntities(3):
        parts = []
        types, _, nodes = gmsh.model.mesh.getElements(3, tag)
        for etype, enodes in zip(types, nodes, strict=True):
            name, _, _, n = gmsh.model.mesh.getElementProperties(etype)[:4]
            cells = xyz[lookup[np.asarray(enodes, dtype=np.int64).reshape(-1, n)]]
            if name.startswith("Tetrahedron"):
                parts.append(cells[:, :4])
            elif name.startswith("Hexahedron"):
                parts.append(cells[:, _HEX_TETS].reshape(-1, 4, 3))
        if parts:
            out[tag] = np.concatenate(parts)
    return out


def _check_no_orphan_nodes(spec: MeshSpec) -> None:
    """Refuse mesh nodes that belong to no 3-D cell (a free point, curve or surface in
    the geometry): DOLFINx 0.5 crashes on them (a segmentation fault)."""
    all_nodes = gmsh.model.mesh.getNodes()[0]
    used = np.unique(np.concatenate([n for n in gmsh.model.mesh.getElements(3)[2]] or [[]]))
    orphans = all_nodes.size - np.intersect1d(all_nodes, used).size
    if orphans:
        free = [
            f"{('point', 'curve', 'surface')[d]} {t}"
            for d in (0, 1, 2)
            for _, t in gmsh.model.getEntities(d)
            if not gmsh.model.getAdjacencies(d, t)[0].size
        ][:6]
        raise InputError(
            f"{spec.source}: {orphans} mesh node(s) belong to no 3-D cell — free entities of "
            f"the geometry ({', '.join(free) or 'not bounding any volume'}); embed them in the "
            "volume (gmsh `Point{..} In Volume{..}`) or delete them"
        )


def _check_mesh(spec: MeshSpec, geometry: GeometryReport, order: int) -> dict:
    """Mesh volume against CAD volume per solid (warn past ``volume_tolerance``) and
    elements across the part against what the element order needs (warn)."""
    _check_no_orphan_nodes(spec)
    corners = _cell_corners()
    stats: dict = {"mesh_volume": {}, "mesh_centroid": {}}
    for tag, tets in corners.items():
        v = cad.tet_volumes(tets)
        group = geometry.volume_groups.get(tag, "body")
        stats["mesh_volume"][group] = stats["mesh_volume"].get(group, 0.0) + float(v.sum())
        moment = (cad.tet_centroids(tets) * v[:, None]).sum(axis=0)
        stats["mesh_centroid"][group] = stats["mesh_centroid"].get(group, 0.0) + moment
        if tag in geometry.volumes:
            ratio = float(v.sum()) / geometry.volumes[tag] - 1.0
            if abs(ratio) > spec.volume_tolerance:
                _say(
                    f"warning: solid {tag} ({group}): the mesh volume {v.sum():.6g} is "
                    f"{ratio:+.2%} off the CAD volume {geometry.volumes[tag]:.6g} (more than "
                    f"[mesh] volume_tolerance = {spec.volume_tolerance:g}); its mass and "
                    "stiffness are off by as much — mesh finer where the part is curved or thin"
                )
    for group, moment in stats["mesh_centroid"].items():
        stats["mesh_centroid"][group] = moment / stats["mesh_volume"][group]
    if corners:
        tets = np.concatenate(list(corners.values()))
        extent = geometry.bounding_box[3:] - geometry.bounding_box[:3]
        cell = (tets.max(axis=1) - tets.min(axis=1)).mean(axis=0)
        across = extent / np.maximum(cell, 1e-300)
        need_across, need_along = {1: 2, 2: 1}.get(order, 1), {1: 4, 2: 2}.get(order, 2)
        axis = int(np.argmax(extent))
        if across[axis] < need_along - 0.5 or across.min() < need_across - 0.5:
            counts = ", ".join(f"{'xyz'[i]} {across[i]:.1f}" for i in range(3))
            _say(
                f"warning: {spec.source}: the mesh has about {counts} elements across the "
                f"part; degree-{order} elements need at least {need_along} along its length "
                f"and {need_across} across each other direction to bend — refine the mesh"
            )
        stats["elements_across"] = across
    return stats


def _clamp_triangles(clamp: ClampSelector, geometry: GeometryReport) -> np.ndarray:
    """Corners (t, 3, 3) of the clamped mesh facets (before placement)."""
    names = physical_names(2)
    if clamp.group in names:
        faces = [int(f) for f in gmsh.model.getEntitiesForPhysicalGroup(2, names[clamp.group])]
    else:  # a region over the whole boundary
        faces = sorted(
            {abs(t) for _, t in gmsh.model.getBoundary(gmsh.model.getEntities(3), oriented=False)}
        )
    triangles = np.concatenate(list(_face_triangles(faces).values()))
    if clamp.region is None:
        return triangles
    tol = clamp.tolerance_for(geometry.diagonal)
    inside = clamp.region.contains(triangles.reshape(-1, 3), tol).reshape(-1, 3).all(axis=1)
    if not inside.any():
        raise InputError(
            f"clamp {clamp.region.describe()}: no boundary mesh facet of "
            f"{'faces ' + str(faces) if clamp.group in names else 'the part'} lies inside it "
            f"(part bounding box {cad.format_box(geometry.bounding_box)}); enlarge the region "
            "or move it onto the surface"
        )
    return triangles[inside]


@contextlib.contextmanager
def _region_clamp_group(clamp: ClampSelector, triangles: np.ndarray):
    """For a region clamp: the clamp group is, while converting, a discrete surface
    holding exactly the clamped facets; the face group is restored afterwards."""
    if clamp.region is None:
        yield
        return
    names = physical_names(2)
    faces = None
    if clamp.group in names:
        faces = [int(f) for f in gmsh.model.getEntitiesForPhysicalGroup(2, names[clamp.group])]
        gmsh.model.removePhysicalGroups([(2, names[clamp.group])])
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    xyz = coords.reshape(-1, 3)
    # the facets' node tags, found by coordinates (exact: the same numbers)
    index = {tuple(p): int(t) for p, t in zip(xyz, node_tags, strict=True)}
    tri_nodes = [index[tuple(p)] for p in triangles.reshape(-1, 3)]
    entity = gmsh.model.addDiscreteEntity(2)
    gmsh.model.mesh.addElementsByType(entity, 2, [], tri_nodes)
    group = gmsh.model.addPhysicalGroup(2, [entity])
    gmsh.model.setPhysicalName(2, group, clamp.group)
    try:
        yield
    finally:
        gmsh.model.removePhysicalGroups([(2, group)])
        gmsh.model.removeEntities([(2, entity)])
        if faces is not None:
            tag = gmsh.model.addPhysicalGroup(2, faces)
            gmsh.model.setPhysicalName(2, tag, clamp.group)


def _placement_origin(spec: MeshSpec, triangles: np.ndarray) -> np.ndarray:
    origin = spec.placement.origin
    if not isinstance(origin, str):
        return np.asarray(origin, dtype=float)
    if origin == "clamp centroid":
        areas = cad.triangle_areas(triangles)
        return (triangles.mean(axis=1) * areas[:, None]).sum(axis=0) / areas.sum()
    points = physical_names(0)
    if origin not in points:
        raise InputError(
            f"[geometry] placement origin = {origin!r}: no physical point of that name in "
            f"{spec.source} (physical points: {sorted(points) or 'none'}); give [x, y, z] "
            'or "clamp centroid"'
        )
    entity = gmsh.model.getEntitiesForPhysicalGroup(0, points[origin])[0]
    return np.asarray(gmsh.model.getValue(0, int(entity), []), dtype=float)


def to_dolfinx(
    spec: MeshSpec, clamp: ClampSelector, geometry: GeometryReport, order: int, comm=None
) -> MeshedBody:
    """The mesh gmsh holds, checked against the CAD, as a DOLFINx mesh placed in B.

    Region clamps mark their facets here; the placement ``r_B = A (r − O)`` moves the
    DOLFINx coordinates (a rigid motion: the mesh is the one gmsh made).
    """
    from mpi4py import MPI

    from . import fem

    comm = comm or MPI.COMM_WORLD
    stats: dict = {}
    origin, axes = np.zeros(3), np.eye(3)
    if comm.rank == 0:
        triangles = _clamp_triangles(clamp, geometry)
        stats = _check_mesh(spec, geometry, order)
        stats["clamped_area"] = float(cad.triangle_areas(triangles).sum())
        if spec.placement is not None:
            origin, axes = _placement_origin(spec, triangles), spec.placement.axes
        n_nodes = int(gmsh.model.mesh.getNodes()[0].size)
    else:
        triangles, n_nodes = np.zeros((0, 3, 3)), 0
    n_nodes, origin, axes = comm.bcast((n_nodes, origin, axes), root=0)
    with _region_clamp_group(clamp, triangles) if comm.rank == 0 else contextlib.nullcontext():
        groups = (physical_names(3), physical_names(2)) if comm.rank == 0 else None
        volume_groups, surface_groups = comm.bcast(groups, root=0)
        dmesh, cell_tags, facet_tags = fem.mesh_from_gmsh(gmsh.model, comm)
    if spec.placement is not None:
        x = dmesh.geometry.x
        x[:] = (x - origin) @ axes.T
    stats.update(
        unit_note=geometry.unit_note,
        bounding_box=geometry.bounding_box,
        origin=origin,
        axes=axes,
        cad_volume={
            g: sum(v for t, v in geometry.volumes.items() if geometry.volume_groups.get(t) == g)
            for g in set(geometry.volume_groups.values())
        }
        if geometry.volumes
        else {},
        cad_centroid={
            g: sum(
                geometry.centroids[t] * geometry.volumes[t]
                for t in geometry.volumes
                if geometry.volume_groups.get(t) == g
            )
            for g in set(geometry.volume_groups.values())
        }
        if geometry.volumes
        else {},
        notes=list(geometry.notes),
    )
    for g, moment in stats["cad_centroid"].items():
        stats["cad_centroid"][g] = (moment / stats["cad_volume"][g] - origin) @ axes.T
    if "mesh_centroid" in stats:
        for g, c in stats["mesh_centroid"].items():
            stats["mesh_centroid"][g] = (c - origin) @ axes.T
    return MeshedBody(dmesh, cell_tags, facet_tags, volume_groups, surface_groups, n_nodes, stats)


def mesh_body(
    spec: MeshSpec, clamp: ClampSelector, *, comm=None, order: int | None = None, progress=False
) -> MeshedBody:
    """Run the mesh stage and return the DOLFINx mesh (in B) with its tags.

    Parameters
    ----------
    order : int, optional
        Element degree the mesh is for (default ``spec.order``): the resolution check.
    progress : bool
        Print the unit, bounding box and meshing progress on stderr.

    Raises
    ------
    InputError
        On unreadable geometry, missing groups, selectors outside the part, touching
        solids not bonded, too many cells, no 3-D cells, mixed cell types.
    """
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    order = spec.order if order is None else order
    with GmshSession():
        geometry = None
        if comm.rank == 0:
            geometry = build_gmsh_model(spec, clamp)
            if progress:
                _say(f"  geometry: {geometry.unit_note}")
                _say(
                    "  bounding box "
                    f"{cad.format_box(geometry.bounding_box, spec.length_unit)} (CAD frame)"
                )
            for note in geometry.notes:
                _say(f"  {note}")
            keep_only_clamp_surface_group(clamp.group)
            generate_mesh(spec, progress=progress, report_size=True)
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
        geometry = comm.bcast(geometry, root=0)
        body = to_dolfinx(spec, clamp, geometry, order, comm)
    if progress and spec.placement is not None:
        _say(f"  placement: {spec.placement.describe(body.stats['origin'])}")
    if progress and clamp.region is not None:
        _say(f"  clamped area {body.stats['clamped_area']:.6g} {spec.length_unit}²")
    return body


def mesh_attributes(body: MeshedBody, materials: dict) -> dict:
    """The ``/mesh`` attributes of the model (:attr:`FlexibleBodyModel.mesh_attributes`):
    unit note, CAD bounding box, placement (O in CAD coordinates, axes as rows), clamped
    area, and the CAD's mass and centre of mass (in B) from the CAD volumes."""
    s = body.stats
    out = {
        "length_unit_note": s.get("unit_note", ""),
        "cad_bounding_box": np.asarray(s.get("bounding_box", np.full(6, np.nan)), dtype=float),
        "placement_origin": np.asarray(s.get("origin", np.zeros(3)), dtype=float),
        "placement_axes": np.asarray(s.get("axes", np.eye(3)), dtype=float),
        "clamped_area": float(s.get("clamped_area", np.nan)),
    }
    volumes, centroids = s.get("cad_volume", {}), s.get("cad_centroid", {})
    if volumes and all(g in materials for g in volumes):
        mass = sum(materials[g].density * v for g, v in volumes.items())
        out["cad_mass"] = float(mass)
        out["cad_centre_of_mass"] = (
            sum(materials[g].density * volumes[g] * centroids[g] for g in volumes) / mass
        )
        out["cad_volume"] = float(sum(volumes.values()))
    if s.get("mesh_volume"):
        out["mesh_volume"] = float(sum(s["mesh_volume"].values()))
    return out
