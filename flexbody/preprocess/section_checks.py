"""Plausibility of a structure's beam sections and shell thicknesses against its mesh.

A beam or shell element family is a theory of a body that is *slender* or *thin*; a
section or a thickness typed in the wrong length unit (mm² read as m²: A × 10⁶, I × 10¹²,
t × 10³) makes a body that no such theory describes, and builds without an error.  Each
group is checked against its own mesh (:func:`section_warnings`):

**Beams** (``family = "beam"``), with L the group's extent (the diagonal of its nodes'
bounding box, at least as long as any straight member of it) and r = √(max(Iy, Iz)/A) the
larger radius of gyration:

* L/r < 2: *no beam theory applies.*  r² is the variance of the section's coordinate
  over its area, and no distribution on an interval of length h has a variance above
  h²/4 (Popoviciu's inequality), so r ≤ h/2 for any section of depth h, and L/r < 2
  means every member is shorter than its section is deep.
* Euler–Bernoulli only: its neglect of shear deformation stiffens the first bending
  mode of a span by about δ = ½ (π r/L)² E/(k G) (Timoshenko's correction of a
  pinned–pinned span, with k the section's shear coefficient, G = E/(2(1 + ν))).
  δ > 10 % (L/r below 12.3 for steel's ν = 0.3 and k = 0.85) warns, naming
  ``theory = "timoshenko"``.  The estimate is a pinned span's first mode: a cantilever's
  first mode, of longer wavelength, is stiffened (1.875/π)² ≈ 0.36 as much, its higher
  modes more; L is at least any span, so a frame's shorter spans are stiffened more
  than estimated.
* √A > L: a section larger than the member (A ≤ width × depth ≤ its largest dimension²).
* Iy + Iz below A²/(2π) by more than 10³ (explicit sections only): the solid circle has
  the least polar moment of all sections of an area A, A²/(2π), so no section has it; an
  idealized section (EI and EA chosen independently, as the shipped two-boom specs are,
  5.3× below) or a cable's reduced I lies a few times below, while A and I in different
  length units put it 10⁸ (cm² with m⁴) to 10¹² (mm² with m⁴) below.

**Shells and membranes** (``family = "shell"`` / ``"membrane"``), with b the group's
smaller in-plane size (the second of its nodes' extents along their principal axes: the
width of a flat plate, the diameter of a dish):

* t > b: *no shell theory applies* (the "shell" is thicker than it is wide).
* Shells only (the flat DKT element is Kirchhoff's thin-shell theory): neglecting
  transverse shear stiffens the first bending mode by about
  δ = (π² / 24) (t/b)² E/((1 − ν²) k G), k = 5/6 (a plate strip in cylindrical bending
  as a beam of r² = t²/12 and modulus E/(1 − ν²)); δ > 10 % (t/b above 0.27 for
  ν = 0.3) warns.

Each is a warning (``warnings.warn``), not a refusal, as for the material constants
(:mod:`flexbody.preprocess.material_checks`): a stubby member or a thick block may be
modelled knowingly, while a unit slip moves the ratio by 10³ and the warning, with the
numbers, the likely slip and the fix, is impossible to miss.  The slip named is the first
of mm, in, cm (typed as the spec's length unit) whose undoing clears every warning of the
group.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping

import numpy as np

from flexbody.core.units import SI_FACTORS, UNIT_SYSTEMS

__all__ = [
    "BEAM_MIN_SLENDERNESS",
    "POLAR_MOMENT_SLACK",
    "beam_problems",
    "shell_problems",
    "warning_line",
    "SHEAR_ERROR_LIMIT",
    "beam_shear_error",
    "group_extent",
    "in_plane_size",
    "section_warnings",
    "shell_shear_error",
    "warn_implausible_sections",
]

#: L/r below which no beam theory applies (every member shorter than its section's depth).
BEAM_MIN_SLENDERNESS = 2.0
#: Estimated stiffening of the first bending mode by a theory without shear deformation
#: (Euler–Bernoulli beams, Kirchhoff/DKT shells) above which the build warns.
SHEAR_ERROR_LIMIT = 0.10
#: How far below A²/(2π) an explicit section's Iy + Iz may lie before the build warns:
#: an idealized section (EI and EA chosen independently) lies a few times below the bound
#: (the shipped two-boom specs 5.3×), a cable's reduced I further; A and I in different
#: length units put it 10⁸ (cm² with m⁴) to 10¹² (mm² with m⁴) below.
POLAR_MOMENT_SLACK = 1e3
#: Kirchhoff plate's transverse shear coefficient (Mindlin's 5/6) in the shell estimate.
_PLATE_SHEAR_FACTOR = 5.0 / 6.0
#: Length units a section is often typed in, with their metres (tried in this order).
_SLIP_UNITS = (("mm", 1e-3), ("in", 0.0254), ("cm", 1e-2))


def group_extent(points: np.ndarray) -> float:
    """The diagonal of the points' axis-aligned bounding box [length] (0 for < 2 points)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if points.shape[0] < 2:
        return 0.0
    return float(np.linalg.norm(np.ptp(points, axis=0)))


def in_plane_size(points: np.ndarray) -> float:
    """The smaller in-plane size of a surface's nodes [length].

    The points' extents along their principal axes (the eigenvectors of their
    covariance), sorted, and the second largest returned: for a flat plate its width,
    for a dish or a cylinder the smaller of diameter and length.

    Parameters
    ----------
    points : (n, 3) array

    Returns
    -------
    float
        0 for fewer than 3 points.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if points.shape[0] < 3:
        return 0.0
    centred = points - points.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)
    extents = np.sort(np.ptp(centred @ vectors, axis=0))
    return float(extents[1])


def beam_shear_error(slenderness: float, poisson_ratio: float, shear_factor: float) -> float:
    """δ = ½ (π / λ)² E/(k G): Euler–Bernoulli's overestimate of a span's first bending
    frequency at slenderness λ = L/r (Timoshenko's first-order shear correction, pinned
    ends), G = E/(2(1 + ν))."""
    return 0.5 * (math.pi / slenderness) ** 2 * 2.0 * (1.0 + poisson_ratio) / shear_factor


def shell_shear_error(thickness_ratio: float, poisson_ratio: float) -> float:
    """δ = (π²/24) (t/b)² E/((1 − ν²) k G), k = 5/6: Kirchhoff theory's overestimate of a
    plate's first bending frequency over a span b (the beam estimate of
    :func:`beam_shear_error` for a strip, r² = t²/12, modulus E/(1 − ν²))."""
    nu = poisson_ratio
    ratio = 2.0 * (1.0 + nu) / ((1.0 - nu**2) * _PLATE_SHEAR_FACTOR)
    return math.pi**2 / 24.0 * thickness_ratio**2 * ratio


def beam_problems(
    extent: float,
    area: float,
    second_moments: tuple[float, float],
    *,
    theory: str = "timoshenko",
    poisson_ratio: float = 0.3,
    shear_factor: float = 5.0 / 6.0,
    bending: bool = True,
    scale: float = 1.0,
    of: str = "the group's",
) -> list[str]:
    """What is implausible of a beam group (the checks of the module docstring).

    Parameters
    ----------
    extent : float
        L, the group's extent (:func:`group_extent`) [length].
    area : float
        A [length²].
    second_moments : (float, float)
        Iy, Iz [length⁴].
    theory : {"euler-bernoulli", "timoshenko"}
        Euler–Bernoulli adds the shear-deformation check.
    poisson_ratio, shear_factor : float
        ν and the smaller shear coefficient k (Euler–Bernoulli's check).
    bending : bool
        False for a rod (axial and torsion only, no I): √A > L is its only check.
    scale : float
        A factor on every length of the section (A × scale², I × scale⁴): the values
        with a unit slip undone.
    of : str
        Whose extent L is, for the message ("the group's", "the member's").

    Returns
    -------
    list of str
        One clause per failed check; empty when plausible.
    """
    area = area * scale**2
    out = []
    larger = (
        [
            f"√A = {math.sqrt(area):.4g} exceeds {of} extent L = {extent:.4g}: the "
            "section is larger than the member"
        ]
        if math.sqrt(area) > extent
        else []
    )
    if not bending:
        return larger
    second = max(second_moments) * scale**4
    polar = sum(second_moments) * scale**4
    radius = math.sqrt(second / area)
    slenderness = extent / radius
    if slenderness < BEAM_MIN_SLENDERNESS:
        out.append(
            f"slenderness L/r = {slenderness:.3g} (L = {extent:.4g}, {of} extent; "
            f"r = √(I/A) = {radius:.4g}) is below {BEAM_MIN_SLENDERNESS:g}: every member is "
            "shorter than its section is deep (r ≤ depth/2 for any section), which no beam "
            "theory describes"
        )
    elif theory == "euler-bernoulli":
        delta = beam_shear_error(slenderness, poisson_ratio, shear_factor)
        if delta > SHEAR_ERROR_LIMIT:
            out.append(
                f"slenderness L/r = {slenderness:.3g} (L = {extent:.4g}, {of} extent; "
                f"r = √(I/A) = {radius:.4g}) is so low that Euler–Bernoulli theory, "
                "which neglects shear deformation, makes the first bending frequency about "
                f"{100 * delta:.0f} % too high (½ (π r/L)² E/(k G), more than "
                f'{100 * SHEAR_ERROR_LIMIT:.0f} %): use theory = "timoshenko" if the member '
                "is this stubby"
            )
    out += larger
    least = area**2 / (2.0 * math.pi)
    if polar * POLAR_MOMENT_SLACK < least:
        out.append(
            f"Iy + Iz = {polar:.4g} is {least / polar:.3g}× below A²/(2π) = {least:.4g}, "
            "the least polar moment any section of area A has (a solid circle): A and I "
            "seem to be in different units (A in mm² with I in m⁴ is a factor 1e12)"
        )
    return out


def shell_problems(
    size: float,
    thickness: float,
    *,
    family: str = "shell",
    poisson_ratio: float = 0.3,
    thin: bool = True,
    scale: float = 1.0,
    of: str = "the group's",
) -> list[str]:
    """What is implausible of a shell or membrane group (the module docstring's checks).

    Parameters
    ----------
    size : float
        b, the group's smaller in-plane size (:func:`in_plane_size`) [length].
    thickness : float
        t [length].
    family : {"shell", "membrane"}
        For the message.
    poisson_ratio : float
        ν, for the thin-shell check.
    thin : bool
        The element is Kirchhoff's thin shell (the spec's DKT): adds the
        transverse-shear check (a membrane or a Mindlin shell has none).
    scale : float
        A factor on the thickness: its value with a unit slip undone.
    of : str
        Whose size b is, for the message ("the group's", "the surface's").

    Returns
    -------
    list of str
        One clause per failed check; empty when plausible.
    """
    thickness = thickness * scale
    ratio = thickness / size
    if ratio > 1.0:
        return [
            f"thickness t = {thickness:.4g} exceeds b = {size:.4g}, {of} smaller "
            f"in-plane size (t/b = {ratio:.3g}): no {family} theory describes a surface "
            "thicker than it is wide"
        ]
    if thin:
        delta = shell_shear_error(ratio, poisson_ratio)
        if delta > SHEAR_ERROR_LIMIT:
            return [
                f"thickness t = {thickness:.4g} against b = {size:.4g}, {of} smaller "
                f"in-plane size (t/b = {ratio:.3g}), is too thick for the thin (Kirchhoff, "
                "DKT) shell: neglecting transverse shear makes the first bending frequency "
                f"about {100 * delta:.0f} % too high (more than {100 * SHEAR_ERROR_LIMIT:.0f} %); "
                "model a part this thick with solid elements"
            ]
    return []


def _slip(units: str | None, problems) -> tuple[str, float] | None:
    """The first usual length unit whose values, typed as ``units``' length, explain the
    problems (undoing it leaves none), and the factor ``scale`` on lengths that undoes
    it; None when none does or the units are unknown."""
    if units is None:
        return None
    metres = SI_FACTORS[units]["length"]
    for unit, unit_metres in _SLIP_UNITS:
        scale = unit_metres / metres
        if scale < 1.0 and not problems(scale):
            return unit, scale


def warning_line(label: str, check, units: str | None, values: str, fix: str) -> str | None:
    """``label: <problems>; <likely slip and fix>``, or None when ``check(1)`` finds none.

    Parameters
    ----------
    label : str
        Where: the spec file and group, or the deck's card.
    check : callable
        ``check(scale) -> list of str``: the problems with every length × ``scale``
        (:func:`beam_problems`, :func:`shell_problems`).
    units : str or None
        The spec's unit system, for the likely slip (None: not named).
    values : str
        What to check ("the thickness"), for the message.
    fix : str
        How to undo a slip, with ``{s}``, ``{s2}``, ``{s4}`` for scale, scale², scale⁴.

    Returns
    -------
    str or None
    """
    problems = check(1.0)
    if not problems:
        return None
    slip = _slip(units, check)
    if slip:
        unit, scale = slip
        how = fix.format(s=scale, s2=scale**2, s4=scale**4)
        why = f"likely {values} in {unit} typed as {UNIT_SYSTEMS[units]['length']}: {how}"
    else:
        why = f"check that {values} is in the length unit of the node coordinates"
    return f"{label}: {'; '.join(problems)}; {why}"


def section_warnings(
    groups: Mapping[str, object],
    nodes: np.ndarray,
    cells: Mapping[str, np.ndarray],
    units: str | None = None,
    where: str = "",
) -> list[str]:
    """One line per beam or shell group whose section or thickness is implausible.

    Parameters
    ----------
    groups : mapping of str to BeamGroup, ShellGroup or MassGroup
        Parsed ``[groups.<name>]`` tables (:func:`flexbody.preprocess.structural.spec.
        parse_groups`); masses are not checked.
    nodes : (n, 3) array
        Node coordinates [length].
    cells : mapping of str to (m, k) int array
        Per group name, the node indices of its cells (lines, or triangles and quads in
        one array or several rows; only the set of nodes matters).
    units : str, optional
        The spec's unit system (a key of :data:`flexbody.core.units.UNIT_SYSTEMS`), for
        the likely unit slip; None: the slip is named in general terms.
    where : str
        The spec file, for the message.

    Returns
    -------
    list of str
        Empty when every group passes the checks of the module docstring.
    """
    nodes = np.asarray(nodes, dtype=float)
    prefix = f"{where}: " if where else ""
    lines = []
    for name, group in groups.items():
        kind = getattr(group, "family", None)  # (duck-typed: no import of the family)
        if name not in cells or kind not in ("beam", "shell", "membrane"):
            continue
        points = nodes[np.unique(np.asarray(cells[name], dtype=int).ravel())]
        if kind == "beam":
            extent = group_extent(points)
            if not extent > 0:
                continue
            sec = group.section

            def check(scale: float, g=group, e=extent, sec=sec) -> list[str]:
                return beam_problems(
                    e,
                    sec.area,
                    (sec.second_moment_y, sec.second_moment_z),
                    theory=g.theory,
                    poisson_ratio=g.material.poisson_ratio,
                    shear_factor=min(sec.shear_factor_y, sec.shear_factor_z),
                    scale=scale,
                )

            values = "the section (A, Iy, Iz, J, Ip, or a tube's or rectangle's dimensions)"
            fix = (
                "multiply A by {s2:.4g}, Iy, Iz, J, Ip by {s4:.4g}, or a tube's or "
                "rectangle's dimensions by {s:.4g}"
            )
        else:
            size = in_plane_size(points)
            if not size > 0:
                continue

            def check(scale: float, g=group, b=size) -> list[str]:
                return shell_problems(
                    b,
                    g.thickness,
                    family=g.family,
                    poisson_ratio=g.material.poisson_ratio,
                    thin=g.family == "shell",
                    scale=scale,
                )

            values = "the thickness"
            fix = "multiply the thickness by {s:.4g}"
        line = warning_line(f"{prefix}[groups.{name}] ({group.family})", check, units, values, fix)
        if line:
            lines.append(line)
    return lines


def warn_implausible_sections(
    groups: Mapping[str, object],
    nodes: np.ndarray,
    cells: Mapping[str, np.ndarray],
    units: str | None = None,
    where: str = "",
) -> None:
    """:func:`warnings.warn` each line of :func:`section_warnings` (a ``UserWarning``)."""
    for line in section_warnings(groups, nodes, cells, units, where):
        warnings.warn(line, UserWarning, stacklevel=2)
