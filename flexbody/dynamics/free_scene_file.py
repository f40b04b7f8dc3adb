"""Free scenes in a scene file: ``[motion] type = "free"``, ``[hub]``, ``[[loads]]``.

In a free scene B's motion is an unknown of the run (paper Eqs. 39–41: 6 + ν unknown
speeds).  The ``[motion]`` table says which rigid DOFs are held, B's initial state and
what drives the held DOFs; ``[hub]`` adds a rigid part to the body; ``[[loads]]`` are
forces and torques on that hub (docs/scene-format.md, "Free scenes").
:func:`free_motion_from_scene` reads and validates all three, with no model, into a
frozen :class:`FreeMotion`; :mod:`flexbody.dynamics.free_scene` binds it to a model and
runs it.

**The rigid DOFs** (``fixed``): ``x, y, z`` — the position of O along N's axes — and
``rx, ry, rz`` — rotation about B's axes b1, b2, b3.  A held DOF keeps its initial
value (zero rate), or follows ``prescribed`` (a motion table ``t,v1,v2,v3,w1,w2,w3``
of B components, which drives the held DOFs only).  The equations use B components
(``v = u1..3``, ``ω = u4..6``, docs/design.md §2), so a held translation must be a
constant direction in B: all of ``x, y, z`` together (O pinned, ``v = 0``), or a
subset whose N axes lie along B axes at the initial attitude and stay there — B may
then turn only about the held axis (one held translation) or about the normal of the
held plane (two).  The held B speeds are then the B components along those axes.

Every problem is one :class:`~flexbody.core.errors.SceneError` line naming the scene
file, the table and key, what is wrong and how to fix it.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexbody.core.errors import SceneError

from .hub import LOAD_FRAMES, LOAD_KINDS, Hub, HubLoad, LoadTable, Pulse
from .kinematics import load_coefficients, quaternion_to_matrix
from .motion import TabulatedMotion, overshoot_warning
from .scene_motion import FREE_MOTION_KEYS, TABLE_COLUMNS, read_table_columns, warn_overshoot
from .scene_toml import Table, describe, is_number

__all__ = [
    "FIXED_NAMES",
    "FREE_KEYS",
    "HUB_KEYS",
    "LOAD_KEYS",
    "PULSE_KEYS",
    "LOAD_TABLE_COLUMNS",
    "FreeMotion",
    "free_motion_from_scene",
    "read_hub",
    "read_loads",
]

#: The rigid DOFs ``fixed`` may name: O's position along N's axes, rotation about B's axes.
FIXED_NAMES: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
#: Keys of ``[motion]`` with ``type = "free"``.
FREE_KEYS: tuple[str, ...] = ("type", *FREE_MOTION_KEYS)
#: Keys of ``[hub]``.
HUB_KEYS: tuple[str, ...] = ("mass", "centre", "inertia")
#: Keys of each ``[[loads]]`` table.
LOAD_KEYS: tuple[str, ...] = ("kind", "frame", "table", "pulse", "point")
#: Keys of a load's ``pulse``.
PULSE_KEYS: tuple[str, ...] = ("amplitude", "rise_time", "axis")
#: Header of a load table CSV file.
LOAD_TABLE_COLUMNS: tuple[str, ...] = ("t", "x", "y", "z")

_AXIS = ("b1", "b2", "b3")
#: What to do about a table whose spline leaves its tabulated range.
_SAMPLES_FIX = (
    "add samples near the corners of the table (where a column starts or stops changing), "
    "so that the spline follows the intended profile"
)
_SPEED_COLUMNS = TABLE_COLUMNS[1:]  # v1, v2, v3, w1, w2, w3
#: A direction counts as along a B axis within this (cosine 1 − 1e-9).
_ALIGNED = 1.0 - 1e-9


@dataclass(frozen=True, eq=False)
class FreeMotion:
    """A free scene's ``[motion]``, ``[hub]`` and ``[[loads]]``, validated (no model).

    Attributes
    ----------
    fixed : tuple of str
        Held rigid DOFs, in the order of :data:`FIXED_NAMES`.
    held_speeds : tuple of int
        The B speeds they hold, sorted indices into ``(v1, v2, v3, w1, w2, w3)``.
    initial_velocity : (3,) ndarray
        Velocity of O at t = 0, N's axes [length/time].
    initial_rates : (3,) ndarray
        ω at t = 0, B's axes [rad/time].
    initial_attitude : (4,) ndarray
        Unit quaternion of B in N, scalar first.
    initial_position : (3,) ndarray
        O in N [length].
    prescribed : TabulatedMotion or None
        What drives the held DOFs (B components); None holds them.
    prescribed_file : Path or None
        Its CSV file.
    hub : Hub or None
    loads : tuple of HubLoad
    scene_path : Path
        The scene file (for messages).
    """

    fixed: tuple[str, ...]
    held_speeds: tuple[int, ...]
    initial_velocity: np.ndarray
    initial_rates: np.ndarray
    initial_attitude: np.ndarray
    initial_position: np.ndarray
    prescribed: TabulatedMotion | None
    prescribed_file: Path | None
    hub: Hub | None
    loads: tuple[HubLoad, ...]
    scene_path: Path

    @property
    def files(self) -> tuple[Path, ...]:
        """Every table file the motion reads (prescribed table, load tables)."""
        out = [] if self.prescribed_file is None else [self.prescribed_file]
        out += [
            load.profile.file
            for load in self.loads
            if isinstance(load.profile, LoadTable) and load.profile.file is not None
        ]
        return tuple(out)

    def initial_speeds(self) -> np.ndarray:
        """``(v, ω)`` at t = 0 in B components, (6,), the prescribed values set."""
        rot = quaternion_to_matrix(self.initial_attitude)
        u0 = np.concatenate([rot.T @ self.initial_velocity, self.initial_rates])
        if self.prescribed is not None:
            state = self.prescribed.state(0.0)
            table = np.concatenate([state.velocity, state.angular_velocity])
            u0[list(self.held_speeds)] = table[list(self.held_speeds)]
        return u0

    def state(self, t: float):
        """Refused: a free scene's motion of B is an unknown of its run."""
        raise SceneError(
            f'scene file {self.scene_path}: [motion] type = "free": B\'s motion is an unknown '
            "of the run, known only once it has run on a model; fix: this step needs a "
            "prescribed motion of B (spin-up, constant, table) — run the scene with "
            "`flexbody run`, or use a prescribed scene here"
        )

    def possible_load_sets(self) -> np.ndarray:
        """(21,) bool: the load sets the run can excite, from the held DOFs alone.

        ``A_k`` (docs/design.md §2) at generic values of every speed and rate that
        the constraints do not keep at zero: a free DOF may move, a held one moves
        only where its prescribed column does.  Exact where a set is zero (it is then
        zero for every motion the scene allows); conservative otherwise.
        """
        rng = np.random.default_rng(20260)
        moving = np.ones(6, dtype=bool)
        changing = np.ones(6, dtype=bool)
        for i in self.held_speeds:
            if self.prescribed is None:
                moving[i] = changing[i] = False
            else:
                column = np.concatenate(
                    [self.prescribed.velocity, self.prescribed.angular_velocity], axis=1
                )[:, i]
                moving[i] = bool(np.any(column != 0.0))
                changing[i] = bool(np.any(column != column[0]))
        speeds = np.where(moving, rng.uniform(0.5, 1.5, 6), 0.0)
        rates = np.where(changing, rng.uniform(0.5, 1.5, 6), 0.0)
        v, w = speeds[0:3], speeds[3:6]
        a0 = rates[0:3] + np.cross(w, v)
        coefficients = load_coefficients(w[None], rates[None, 3:6], a0[None])[0]
        return np.abs(coefficients) > 0.0

    def describe(self) -> str:
        """One line for the run summary."""
        held = ", ".join(self.fixed) if self.fixed else "none (fully free)"
        driven = f", driven by {self.prescribed_file}" if self.prescribed is not None else ""
        hub = "no hub" if self.hub is None else f"hub of mass {self.hub.mass:g}"
        return f"free (held: {held}{driven}; {hub}; {len(self.loads)} load(s))"


# ------------------------------------------------------------------- [motion]
def _fixed(table: Table) -> tuple[str, ...]:
    raw = table.data.get("fixed", [])
    if not (isinstance(raw, list) and all(isinstance(x, str) for x in raw)):
        raise table.error(
            "fixed",
            f"must be a list of DOF names, got {describe(raw)}",
            'write e.g. fixed = ["x", "y", "z"] (names of ' + ", ".join(FIXED_NAMES) + ")",
        )
    for name in raw:
        if name not in FIXED_NAMES:
            close = difflib.get_close_matches(name, FIXED_NAMES, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise table.error(
                "fixed",
                f"{name!r} is not a rigid DOF",
                f"{hint}use x, y, z (O's position along N's axes) and rx, ry, rz (rotation "
                "about B's axes b1, b2, b3)",
            )
    twice = [n for n in FIXED_NAMES if raw.count(n) > 1]
    if twice:
        raise table.error("fixed", f"{twice[0]!r} is listed twice", "name each DOF once")
    return tuple(n for n in FIXED_NAMES if n in raw)


def _attitude(table: Table) -> np.ndarray:
    if not table.has("initial_attitude"):
        return np.array([1.0, 0.0, 0.0, 0.0])
    value = table.data["initial_attitude"]
    example = "[1.0, 0.0, 0.0, 0.0]"
    if not (isinstance(value, list) and len(value) == 4 and all(is_number(v) for v in value)):
        raise table.error(
            "initial_attitude",
            f"must be a quaternion [w, x, y, z] (4 numbers, scalar first), got {describe(value)}",
            f"write initial_attitude = {example}",
        )
    quat = np.array(value, dtype=float)
    norm = float(np.linalg.norm(quat))
    if abs(norm - 1.0) > 1e-3:
        fix = (
            f"give a unit quaternion, e.g. {np.round(quat / norm, 6).tolist()}"
            if norm > 0
            else f"write initial_attitude = {example}"
        )
        raise table.error(
            "initial_attitude", f"{value} is not a unit quaternion (norm {norm:.6g})", fix
        )
    return quat / norm


def _prescribed(
    table: Table, scene_dir: Path, duration: float
) -> tuple[TabulatedMotion | None, Path | None]:
    if not table.has("prescribed"):
        return None, None
    path = (scene_dir / table.string("prescribed", example='"spin.csv"')).resolve()
    values = read_table_columns(table, "prescribed", path, TABLE_COLUMNS, what="motion table")
    _check_cover(table, "prescribed", path, values[:, 0], duration, "motion table")
    motion = TabulatedMotion(
        time=values[:, 0], velocity=values[:, 1:4], angular_velocity=values[:, 4:7]
    )
    warn_overshoot(
        motion,
        f"scene file {table.file}: [motion] prescribed: motion table {path}",
        _SAMPLES_FIX,
    )
    return motion, path


def _check_cover(
    table: Table, key: str, path: Path, t: np.ndarray, duration: float, what: str
) -> None:
    if t[0] > 0.0 or t[-1] < duration:
        raise table.error(
            key,
            f"{what} {path}: covers t = {t[0]:g} … {t[-1]:g}, not the whole run "
            f"t = 0 … {duration:g} ([scene] duration)",
            f"add rows so that the table starts at t ≤ 0 and ends at t ≥ {duration:g}",
        )


def _held_translation_axes(
    table: Table, fixed: tuple[str, ...], rotation: np.ndarray
) -> dict[str, int]:
    """B axis (0..2) along each held N axis, for a partial set of held translations."""
    held = [n for n in ("x", "y", "z") if n in fixed]
    if len(held) in (0, 3):
        return {n: i for i, n in enumerate(("x", "y", "z")) if n in held}
    out = {}
    for name in held:
        axis = rotation.T[:, ("x", "y", "z").index(name)]  # N's axis in B components
        k = int(np.argmax(np.abs(axis)))
        if abs(axis[k]) < _ALIGNED:
            raise table.error(
                "fixed",
                f"{name} (O along N's {name} axis) lies along {np.round(axis, 6).tolist()} in B at "
                "the initial attitude, not along a B axis: holding it alone is no constant "
                "constraint on B's speeds",
                'hold "x", "y" and "z" together (or none), or choose initial_attitude so that '
                f"N's {name} axis is a B axis",
            )
        out[name] = k
    return out


def _turning(fixed: tuple[str, ...], rates: np.ndarray, prescribed) -> list[int]:
    """Rotation axes (0..2) about which B can turn during the run."""
    out = []
    for m, name in enumerate(("rx", "ry", "rz")):
        if name not in fixed:
            out.append(m)
        elif prescribed is not None and np.any(prescribed.angular_velocity[:, m] != 0.0):
            out.append(m)
        elif rates[m] != 0.0:
            out.append(m)
    return out


def _check_invariant_translations(table: Table, held: dict[str, int], turning: list[int]) -> None:
    """A partial set of held translations must keep its B axes: B turns only about them."""
    if len(held) in (0, 3):
        return
    axes = sorted(held.values())
    if len(axes) == 1:
        allowed, plane = axes[0], f"the held axis ({_AXIS[axes[0]]})"
    else:
        allowed = ({0, 1, 2} - set(axes)).pop()
        plane = f"the normal of the held plane ({_AXIS[allowed]})"
    bad = [("rx", "ry", "rz")[m] for m in turning if m != allowed]
    if bad:
        names = ", ".join(held)
        need = [n for i, n in enumerate(("rx", "ry", "rz")) if i != allowed]
        raise table.error(
            "fixed",
            f"holding {names} alone needs B to turn about {plane} only, but {', '.join(bad)} "
            "can turn (free, or driven by prescribed, or with an initial rate)",
            f"add {' and '.join(need)} to fixed (held at 0), or hold x, y and z together",
        )


def _check_table_columns(table: Table, motion: TabulatedMotion, held_speeds: tuple[int, ...], path):
    columns = np.concatenate([motion.velocity, motion.angular_velocity], axis=1)
    for i, name in enumerate(_SPEED_COLUMNS):
        if i not in held_speeds and np.any(columns[:, i] != 0.0):
            raise table.error(
                "prescribed",
                f"motion table {path}: column {name} is not zero, but it drives no fixed DOF "
                "(the table drives the fixed DOFs only)",
                f"set column {name} to 0, or fix the DOF it drives",
            )


def _check_initial_values(
    table: Table,
    fixed: tuple[str, ...],
    held: dict[str, int],
    velocity: np.ndarray,
    rates: np.ndarray,
    prescribed: TabulatedMotion | None,
    rotation: np.ndarray,
) -> None:
    """Given initial values on held DOFs must be 0 (held) or the table's value at t = 0."""
    start = None if prescribed is None else prescribed.state(0.0)
    # the table's velocity in N (its B components off the held axes are zero)
    table_n = None if start is None else rotation @ start.velocity
    for name in held:
        i = ("x", "y", "z").index(name)
        if velocity[i] == 0.0:
            continue
        table_value = None if table_n is None else float(table_n[i])
        if table_value is None or not np.isclose(velocity[i], table_value, rtol=1e-9, atol=0.0):
            source = (
                "held at its initial position"
                if start is None
                else f"driven by prescribed, whose value at t = 0 is {table_value:g}"
            )
            raise table.error(
                "initial_velocity",
                f"its {name} component is {velocity[i]:g}, but {name} is fixed ({source})",
                f"give {0.0 if table_value is None else table_value:g} there, or remove "
                f"{name!r} from fixed",
            )
    for m, name in enumerate(("rx", "ry", "rz")):
        if name not in fixed or rates[m] == 0.0:
            continue
        table_value = None if start is None else float(start.angular_velocity[m])
        if table_value is None or not np.isclose(rates[m], table_value, rtol=1e-9, atol=0.0):
            source = (
                "held: it does not turn"
                if start is None
                else f"driven by prescribed, whose w{m + 1} at t = 0 is {table_value:g}"
            )
            raise table.error(
                "initial_rates",
                f"its {name} component is {rates[m]:g}, but {name} is fixed ({source})",
                f"give {0.0 if table_value is None else table_value:g} there, remove {name!r} "
                "from fixed, or drive it with prescribed",
            )


# ---------------------------------------------------------------------- [hub]
def read_hub(data: Mapping, file: Path) -> Hub | None:
    """``[hub]`` of ``data``, validated (None when absent)."""
    if "hub" not in data:
        return None
    table = Table(file, "[hub]", data["hub"], HUB_KEYS)
    mass = table.number("mass", example="10.0", required=True, strictly_positive=True)
    centre = table.vector3("centre", example="[0.0, 0.0, 0.0]", default=(0.0, 0.0, 0.0))
    if not table.has("inertia"):
        raise table.error(
            "inertia",
            "missing required key",
            "add the inertia about the hub's centre in B's axes: three principal values, "
            "inertia = [1.0, 1.0, 1.0], or a symmetric matrix [[..], [..], [..]]",
        )
    return Hub(mass=mass, centre=centre, inertia=_inertia(table))


def _inertia(table: Table) -> np.ndarray:
    value = table.data["inertia"]
    example = "[1.0, 1.0, 1.0] (principal values) or [[1, 0, 0], [0, 1, 0], [0, 0, 1]]"
    if isinstance(value, list) and len(value) == 3 and all(is_number(v) for v in value):
        matrix = np.diag(np.array(value, dtype=float))
    elif (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(r, list) and len(r) == 3 and all(is_number(v) for v in r) for r in value)
    ):
        matrix = np.array(value, dtype=float)
    else:
        raise table.error(
            "inertia",
            f"must be 3 principal values or a 3 × 3 matrix, got {describe(value)}",
            f"write inertia = {example}",
        )
    scale = float(np.max(np.abs(matrix)))
    asym = float(np.max(np.abs(matrix - matrix.T)))
    if asym > 1e-9 * max(scale, 1e-300):
        raise table.error(
            "inertia",
            f"is not symmetric (largest |I_ab − I_ba| = {asym:.3g})",
            "give a symmetric matrix (I_ab = I_ba)",
        )
    eig = np.linalg.eigvalsh(0.5 * (matrix + matrix.T))
    if not eig[0] > 0.0:
        raise table.error(
            "inertia",
            f"is not positive definite (principal values {', '.join(f'{e:.6g}' for e in eig)})",
            "give an inertia about the hub's centre whose principal values are all > 0",
        )
    if eig[2] > (eig[0] + eig[1]) * (1.0 + 1e-9):
        raise table.error(
            "inertia",
            f"principal values {', '.join(f'{e:.6g}' for e in eig)} break I₃ ≤ I₁ + I₂, which "
            "every rigid body satisfies",
            "check the values (and that they are about the hub's centre, not about O)",
        )
    return 0.5 * (matrix + matrix.T)


# -------------------------------------------------------------------- [[loads]]
def read_loads(data: Mapping, file: Path, scene_dir: Path, duration: float) -> tuple[HubLoad, ...]:
    """``[[loads]]`` of ``data``, validated (the held-DOF check is separate)."""
    raw = data.get("loads", [])
    if not (isinstance(raw, list) and all(isinstance(x, Mapping) for x in raw)):
        raise SceneError(
            f"scene file {file}: [[loads]]: must be an array of tables, got {describe(raw)}; "
            'fix: write one [[loads]] table per load, with kind = "torque" or "force"'
        )
    return tuple(
        _load(Table(file, f"[[loads]] #{i}", entry, LOAD_KEYS), scene_dir, duration)
        for i, entry in enumerate(raw, start=1)
    )


def _load(table: Table, scene_dir: Path, duration: float) -> HubLoad:
    kind = table.string("kind", example='"torque"')
    if kind not in LOAD_KINDS:
        raise table.error(
            "kind", f"{kind!r} is not a load kind", 'write kind = "torque" or "force"'
        )
    frame = table.string("frame", example='"B"', default="B")
    if frame not in LOAD_FRAMES:
        raise table.error(
            "frame",
            f"{frame!r} is not a frame",
            'write frame = "B" (components in B\'s axes) or "N" (in N\'s axes)',
        )
    if kind == "torque" and table.has("point"):
        raise table.error(
            "point",
            "a torque is a couple: it has no point of application",
            "remove point, or make the load a force",
        )
    point = table.vector3("point", example="[0.0, 0.0, 0.0]", default=(0.0, 0.0, 0.0))
    given = [k for k in ("table", "pulse") if table.has(k)]
    if len(given) != 1:
        problem = "both a table and a pulse are given" if given else "neither a table nor a pulse"
        raise table.error(
            None,
            problem,
            'give either table = "load.csv" (columns t,x,y,z) or pulse = { amplitude = 1.0, '
            "rise_time = 0.5, axis = [0.0, 0.0, 1.0] }",
        )
    if given[0] == "pulse":
        pulse = Table(table.file, f"{table.where} pulse", table.data["pulse"], PULSE_KEYS)
        amplitude = pulse.number("amplitude", example="1.0", required=True)
        if amplitude == 0.0:
            raise pulse.error(
                "amplitude", "is 0: the load does nothing", "give its size, or remove the load"
            )
        rise = pulse.number("rise_time", example="0.5", required=True, strictly_positive=True)
        axis = pulse.vector3("axis", example="[0.0, 0.0, 1.0]")
        if not np.any(axis):
            raise pulse.error("axis", "must not be the zero vector", "give the load's direction")
        profile: Pulse | LoadTable = Pulse(amplitude, rise, axis / np.linalg.norm(axis))
    else:
        path = (scene_dir / table.string("table", example='"load.csv"')).resolve()
        values = read_table_columns(table, "table", path, LOAD_TABLE_COLUMNS, what="load table")
        _check_cover(table, "table", path, values[:, 0], duration, "load table")
        if not np.any(values[:, 1:4]):
            raise table.error(
                "table", f"load table {path}: every value is 0: the load does nothing", "remove it"
            )
        profile = LoadTable(time=values[:, 0], values_at_rows=values[:, 1:4], file=path)
        overshoot_warning(
            f"scene file {table.file}: {table.where} table: load table {path}",
            profile.time,
            profile.values_at_rows,
            profile.coefficients,
            LOAD_TABLE_COLUMNS[1:],
            _SAMPLES_FIX,
        )
    return HubLoad(kind=kind, frame=frame, profile=profile, point=point)


def _directions(load: HubLoad) -> np.ndarray:
    """The load's directions, its own frame: the pulse axis or the table's rows, (m, 3)."""
    if isinstance(load.profile, Pulse):
        return np.asarray(load.profile.axis, dtype=float)[None]
    return load.profile.values_at_rows


def _check_loads_on_free_dofs(
    file: Path,
    loads: tuple[HubLoad, ...],
    fixed: tuple[str, ...],
    held: dict[str, int],
    turning: list[int],
    rotation: np.ndarray,
) -> None:
    """Refuse a load that acts on held DOFs only (the support would take all of it).

    Exact for what does not depend on the attitude: torques in B's axes, in N's axes
    while B does not turn; forces along N's axes or B's fixed ones; a force's moment
    about O while no rotation is free.  A load whose effect on a free DOF depends on
    the attitude is accepted.
    """
    free_rot = [m for m, n in enumerate(("rx", "ry", "rz")) if n not in fixed]
    held_n = [("x", "y", "z").index(n) for n in held]
    for i, load in enumerate(loads, start=1):
        rows = _directions(load)
        scale = float(np.max(np.abs(rows)))
        on_free: bool
        if load.kind == "torque":
            if load.frame == "N" and turning:
                continue  # its B components change as B turns
            body = rows if load.frame == "B" else rows @ rotation  # Cᵀ τ_N as rows
            on_free = bool(np.any(np.abs(body[:, free_rot]) > 1e-12 * scale)) if free_rot else False
        else:
            if load.frame == "N":
                free_n = [a for a in range(3) if a not in held_n]
                on_free = bool(np.any(np.abs(rows[:, free_n]) > 1e-12 * scale)) if free_n else False
            elif len(held) == 3:
                on_free = False
            elif not held:
                on_free = True
            else:
                free_b = [a for a in range(3) if a not in held.values()]
                on_free = bool(np.any(np.abs(rows[:, free_b]) > 1e-12 * scale))
            if not on_free and np.any(load.point != 0.0) and (free_rot or turning):
                on_free = True  # its moment about O may turn B
        if not on_free:
            dofs = ", ".join(fixed)
            raise SceneError(
                f"scene file {file}: [[loads]] #{i}: the {load.kind} acts on fixed DOFs only "
                f"({dofs}): the support takes all of it and it moves nothing; fix: remove the "
                "load, give it a direction a free DOF feels, or free the DOF"
            )


# ------------------------------------------------------------------ the whole
def free_motion_from_scene(
    data: Mapping, file: Path, scene_dir: Path, duration: float
) -> FreeMotion:
    """The free motion of a scene: ``[motion]`` (``type = "free"``), ``[hub]``, ``[[loads]]``.

    Parameters
    ----------
    data : mapping
        The parsed scene file.
    file : Path
        The scene file (for messages).
    scene_dir : Path
        Its folder (table paths are relative to it).
    duration : float
        ``[scene] duration``: tables must cover it.

    Raises
    ------
    SceneError
        One line per problem: a ``fixed`` name that is not a DOF, a held translation
        that is no constant constraint on B's speeds, initial values that contradict
        the holds, a table that does not cover the run or drives a free DOF, a bad
        hub mass or inertia, a bad load, a load on held DOFs only.
    """
    table = Table(file, "[motion]", data["motion"], FREE_KEYS)
    fixed = _fixed(table)
    velocity = table.vector3("initial_velocity", example="[0.0, 0.0, 0.0]", default=(0, 0, 0))
    rates = table.vector3("initial_rates", example="[0.0, 0.0, 1.0]", default=(0, 0, 0))
    position = table.vector3("initial_position", example="[0.0, 0.0, 0.0]", default=(0, 0, 0))
    attitude = _attitude(table)
    rotation = quaternion_to_matrix(attitude)
    prescribed, prescribed_file = _prescribed(table, scene_dir, duration)
    if prescribed is not None and not fixed:
        raise table.error(
            "prescribed",
            "drives the fixed DOFs, but none is fixed",
            'name the DOFs it drives in fixed (e.g. fixed = ["x", "y", "z", "rz"])',
        )
    held = _held_translation_axes(table, fixed, rotation)
    rotations = {3 + ("rx", "ry", "rz").index(n) for n in fixed if n.startswith("r")}
    held_speeds = tuple(sorted({*held.values(), *rotations}))
    if prescribed is not None:
        _check_table_columns(table, prescribed, held_speeds, prescribed_file)
    _check_initial_values(table, fixed, held, velocity, rates, prescribed, rotation)
    turning = _turning(fixed, rates, prescribed)
    _check_invariant_translations(table, held, turning)
    hub = read_hub(data, file)
    loads = read_loads(data, file, scene_dir, duration)
    _check_loads_on_free_dofs(file, loads, fixed, held, turning, rotation)
    return FreeMotion(
        fixed=fixed,
        held_speeds=held_speeds,
        initial_velocity=velocity,
        initial_rates=rates,
        initial_attitude=attitude,
        initial_position=position,
        prescribed=prescribed,
        prescribed_file=prescribed_file,
        hub=hub,
        loads=loads,
        scene_path=file,
    )
