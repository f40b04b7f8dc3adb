"""The ``[motion]`` table of a scene file: spin-up, constant rates or a 6-DOF table.

:func:`motion_from_scene` validates the table (only the keys of its ``type``)
and builds the prescribed motion of B; :func:`read_motion_table` reads a motion
table CSV file (header :data:`TABLE_COLUMNS`).  Errors are
:class:`~flexbody.core.errors.SceneError` naming the scene file, the table file and
the offending line.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from flexbody.core.errors import SceneError

from .motion import INTERPOLATIONS, ConstantRates, SpinUp, TabulatedMotion, overshoot_warning
from .scene_toml import Table

__all__ = [
    "MOTION_TYPES",
    "TABLE_COLUMNS",
    "FREE_MOTION_KEYS",
    "motion_from_scene",
    "read_motion_table",
    "read_table_columns",
    "warn_overshoot",
]

#: Accepted ``[motion] type`` values ("free": B's motion is an unknown of the run,
#: :mod:`flexbody.dynamics.free_scene_file`).
MOTION_TYPES: tuple[str, ...] = ("spin-up", "constant", "table", "free")
#: The keys of ``type = "free"`` (refused, with that reason, in a prescribed motion).
FREE_MOTION_KEYS: tuple[str, ...] = (
    "fixed",
    "initial_velocity",
    "initial_rates",
    "initial_attitude",
    "initial_position",
    "prescribed",
)
#: Header of a motion table CSV file, in this order.
TABLE_COLUMNS: tuple[str, ...] = ("t", "v1", "v2", "v3", "w1", "w2", "w3")
_MOTION_KEYS = {
    "spin-up": ("type", "axis", "final_rate", "rise_time"),
    "constant": ("type", "velocity", "angular_velocity"),
    "table": ("type", "file", "t", "velocity", "angular_velocity", "interpolation"),
}
#: What to do about a table whose spline leaves its tabulated range.
OVERSHOOT_FIX = (
    "add samples near the corners of the table (where a column starts or stops changing), "
    'or write interpolation = "pchip" in [motion] (no overshoot, C¹)'
)


def read_motion_table(motion: Table, path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Columns t, v, ω of a motion table CSV (``#`` starts a comment line)."""
    values = read_table_columns(motion, "file", path, TABLE_COLUMNS, what="motion table")
    return values[:, 0], values[:, 1:4], values[:, 4:7]


def read_table_columns(
    table: Table, key: str, path: Path, columns: tuple[str, ...], *, what: str
) -> np.ndarray:
    """The numbers of a CSV table file with the header ``columns``, (rows, len(columns)).

    Lines starting with ``#`` and empty lines are ignored; the first column is time
    and must increase strictly.  Errors name the scene file, ``table``'s location and
    ``key``, the table file (``what`` says which kind) and the line.
    """

    def fail(problem: str, fix: str) -> SceneError:
        return table.error(key, f"{what} {path}: {problem}", fix)

    if not path.is_file():
        raise fail(
            "file does not exist (path is relative to the scene file's folder)", "correct the path"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise fail(f"cannot be read ({exc})", "make it a readable UTF-8 CSV file") from exc
    rows = [
        (lineno, row)
        for lineno, row in enumerate(csv.reader(text.splitlines()), start=1)
        if row and "".join(row).strip() and not row[0].lstrip().startswith("#")
    ]
    header_fix = f"the first line must be the header {','.join(columns)}"
    if not rows:
        raise fail("file is empty", header_fix)
    lineno, header = rows[0]
    if tuple(c.strip() for c in header) != columns:
        raise fail(f"line {lineno}: header is {','.join(c.strip() for c in header)!r}", header_fix)
    values = np.empty((len(rows) - 1, len(columns)))
    for i, (lineno, row) in enumerate(rows[1:]):
        if len(row) != len(columns):
            raise fail(
                f"line {lineno}: has {len(row)} fields, expected {len(columns)}",
                "give one value for each of " + ",".join(columns),
            )
        for j, (column, cell) in enumerate(zip(columns, row, strict=True)):
            try:
                number = float(cell)
            except ValueError:
                raise fail(
                    f"line {lineno}, column {column}: {cell.strip()!r} is not a number",
                    "fix the value",
                ) from None
            if not math.isfinite(number):
                raise fail(
                    f"line {lineno}, column {column}: NaN or Inf is not allowed",
                    "give a finite number",
                )
            values[i, j] = number
    if values.shape[0] < 2:
        raise fail(f"at least 2 rows are needed, it has {values.shape[0]}", "add rows")
    line_numbers = [lineno for lineno, _ in rows[1:]]
    bad = np.nonzero(np.diff(values[:, 0]) <= 0.0)[0]
    if bad.size:
        k = int(bad[0])
        raise fail(
            f"time must increase strictly, but line {line_numbers[k + 1]} has "
            f"t = {values[k + 1, 0]!r} after t = {values[k, 0]!r} on line {line_numbers[k]}",
            "sort the rows by t and remove duplicate times",
        )
    return values


def warn_overshoot(motion: TabulatedMotion, what: str, fix: str) -> None:
    """:func:`~flexbody.dynamics.motion.overshoot_warning` for the six columns of a motion
    table (``what`` names it, ``fix`` says what to do)."""
    values = np.concatenate([motion.velocity, motion.angular_velocity], axis=1)
    overshoot_warning(what, motion.time, values, motion.coefficients, TABLE_COLUMNS[1:], fix)


def motion_from_scene(data: Mapping, file: Path, scene_dir: Path):
    """``(type, motion, table file or None)`` from the ``[motion]`` table of ``data``."""
    raw = data["motion"]
    if isinstance(raw, Mapping):
        kind = raw.get("type")
        if kind not in MOTION_TYPES:
            problem = "missing required key" if kind is None else f"{kind!r} is not a motion type"
            raise SceneError(
                f"scene file {file}: [motion] type: {problem}; fix: write type = one of "
                + ", ".join(repr(t) for t in MOTION_TYPES)
            )
        if kind == "free":
            raise ValueError("type = 'free' is read by flexbody.dynamics.free_scene_file")
        misplaced = [key for key in raw if key in FREE_MOTION_KEYS]
        if misplaced:
            raise SceneError(
                f'scene file {file}: [motion] {misplaced[0]}: a key of type = "free" (B\'s '
                f"motion an unknown of the run), not of the prescribed motion type = {kind!r}; "
                f'fix: remove it, or write type = "free"'
            )
        allowed = _MOTION_KEYS[kind]
    else:
        allowed = ("type",)
    table = Table(file, "[motion]", raw, allowed)
    kind = table.data["type"]
    source: Path | None = None
    try:
        if kind == "spin-up":
            axis = table.vector3("axis", example="[0.0, 0.0, 1.0]")
            if not np.any(axis):
                raise table.error(
                    "axis",
                    "must not be the zero vector",
                    "give the spin axis in B, e.g. [0.0, 0.0, 1.0]",
                )
            motion = SpinUp(
                axis=axis,
                final_rate=table.number("final_rate", example="1.5", required=True),
                rise_time=table.number(
                    "rise_time", example="30.0", required=True, strictly_positive=True
                ),
            )
        elif kind == "constant":
            motion = ConstantRates(
                velocity=table.vector3(
                    "velocity", example="[0.0, 0.0, 0.0]", default=(0.0, 0.0, 0.0)
                ),
                angular_velocity=table.vector3(
                    "angular_velocity", example="[0.0, 0.0, 1.0]", default=(0.0, 0.0, 0.0)
                ),
            )
        else:
            inline = [k for k in ("t", "velocity", "angular_velocity") if table.has(k)]
            if table.has("file") and inline:
                raise table.error(
                    "file",
                    f"both a table file and inline columns ({', '.join(inline)}) are given",
                    'use either file = "motion.csv" or inline t, velocity, angular_velocity',
                )
            if table.has("file"):
                source = (scene_dir / table.string("file", example='"motion.csv"')).resolve()
                time, velocity, angular_velocity = read_motion_table(table, source)
            else:
                if not inline:
                    raise table.error(
                        None,
                        "a table motion needs `file` or inline `t`, `velocity`, `angular_velocity`",
                        'add file = "motion.csv" (header t,v1,v2,v3,w1,w2,w3) or the inline arrays',
                    )
                time = table.number_list("t", example="[0.0, 1.0, 2.0]")
                bad = np.nonzero(np.diff(time) <= 0.0)[0]
                if bad.size:
                    k = int(bad[0])
                    raise table.error(
                        "t",
                        f"time must increase strictly, but t[{k + 1}] = {time[k + 1]!r} follows "
                        f"t[{k}] = {time[k]!r} (0-based)",
                        "sort the entries (and the velocity rows with them), remove duplicates",
                    )
                velocity = table.rows3(
                    "velocity", n_rows=time.size, example="[[0.0, 0.0, 0.0], ...]"
                )
                angular_velocity = table.rows3(
                    "angular_velocity", n_rows=time.size, example="[[0.0, 0.0, 0.0], ...]"
                )
            interpolation = table.string("interpolation", example='"pchip"', default="spline")
            if interpolation not in INTERPOLATIONS:
                raise table.error(
                    "interpolation",
                    f"{interpolation!r} is not an interpolation",
                    "write one of " + ", ".join(repr(i) for i in INTERPOLATIONS),
                )
            motion = TabulatedMotion(
                time=time,
                velocity=velocity,
                angular_velocity=angular_velocity,
                interpolation=interpolation,
            )
            warn_overshoot(
                motion,
                f"scene file {file}: "
                + (f"motion table {source}" if source is not None else "[motion] (inline table)"),
                OVERSHOOT_FIX,
            )
    except SceneError as exc:
        if str(exc).startswith(f"scene file {file}"):
            raise
        where = f"motion table {source}" if source is not None else "[motion]"
        raise SceneError(
            f"scene file {file}: {where}: {exc}; fix: correct the motion data there"
        ) from exc
    return kind, motion, source
