"""Scene files: one simulation of one model under one prescribed motion (TOML).

:func:`load_scene` reads and validates a scene file strictly and returns a
frozen :class:`Scene` that holds everything a run needs: the (truncated) model,
the prescribed motion of B, the integrator settings and the output points
resolved to model nodes.  The format is documented in ``docs/scene-format.md``.

Every problem raises :class:`~dynamics.errors.SceneError` whose message names the
scene file, the table and key, what is wrong and how to fix it.
"""

from __future__ import annotations

import csv
import difflib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ModelFileError, SceneError
from .model import FlexibleBodyModel, read_model
from .motion import ConstantRates, SpinUp, TabulatedMotion

try:  # Python ≥ 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10 with tomli installed
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = [
    "load_scene_motion",
    "load_scene_point_positions",
    "THEORY_PRESENT",
    "THEORY_CONVENTIONAL",
    "INTEGRATOR_METHODS",
    "MOTION_TYPES",
    "TABLE_COLUMNS",
    "IntegratorSettings",
    "OutputPoint",
    "Scene",
    "load_scene",
    "nearest_node",
]

#: Theory with the motion-stiffness terms (the paper's solid curves).
THEORY_PRESENT = "present"
#: Theory without them (the paper's dashed "conventional" curves).
THEORY_CONVENTIONAL = "conventional"

#: Accepted ``[integrator] method`` values (matched case-insensitively).
INTEGRATOR_METHODS: tuple[str, ...] = (
    "generalized-alpha",
    "RK45",
    "DOP853",
    "Radau",
    "BDF",
    "LSODA",
)
#: Accepted ``[motion] type`` values.
MOTION_TYPES: tuple[str, ...] = ("spin-up", "constant", "table")
#: Header of a motion table CSV file, in this order.
TABLE_COLUMNS: tuple[str, ...] = ("t", "v1", "v2", "v3", "w1", "w2", "w3")

_SECTIONS = ("scene", "motion", "integrator", "output")
_SCENE_KEYS = (
    "name",
    "model",
    "duration",
    "n_modes",
    "motion_stiffness",
    "compare",
    "damping_ratio",
    "spec",
    "fidelity",
    "tolerance",
)
_MOTION_KEYS = {
    "spin-up": ("type", "axis", "final_rate", "rise_time"),
    "constant": ("type", "velocity", "angular_velocity"),
    "table": ("type", "file", "t", "velocity", "angular_velocity"),
}
_INTEGRATOR_KEYS = ("method", "dt", "rho_inf", "rtol", "atol", "output_interval")
_OUTPUT_KEYS = ("points", "second_order")
_POINT_KEYS = ("name", "position")
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


# ---------------------------------------------------------------- data types
@dataclass(frozen=True)
class IntegratorSettings:
    """Time-integration settings, passed on to ``simulate_prescribed``.

    Attributes
    ----------
    method : str
        One of :data:`INTEGRATOR_METHODS` (canonical spelling).
    dt : float or None
        Fixed step [time] for ``generalized-alpha``; for the adaptive scipy
        methods the output spacing when ``output_interval`` is not given;
        ``None`` lets the engine choose (``simulate.default_time_step``).
    rho_inf : float
        Spectral radius at infinite frequency of generalized-α, 0 ≤ ρ∞ ≤ 1.
    rtol, atol : float
        Tolerances of the adaptive scipy methods (> 0).
    output_interval : float or None
        Spacing of the output samples [time]; ``None``: every step.
    """

    method: str = "generalized-alpha"
    dt: float | None = None
    rho_inf: float = 0.9
    rtol: float = 1e-8
    atol: float = 1e-10
    output_interval: float | None = None


@dataclass(frozen=True, eq=False)
class OutputPoint:
    """A named point whose elastic displacement is reported, snapped to a node.

    Attributes
    ----------
    name : str
        Identifier (letters, digits, underscore; not starting with a digit).
    requested_position : (3,) ndarray
        Position asked for in the scene, B components [length].
    node_index : int
        Index into ``model.nodes`` of the nearest node (lowest index on ties).
    node_position : (3,) ndarray
        Undeformed coordinates of that node, B components [length].
    distance : float
        ``|node_position − requested_position|`` [length].
    """

    name: str
    requested_position: np.ndarray
    node_index: int
    node_position: np.ndarray
    distance: float


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene: model, prescribed motion, integrator and outputs.

    Attributes
    ----------
    path : Path
        The scene file (absolute).
    name : str
        ``[scene] name``.
    model_path : Path
        The model file (absolute; given relative to the scene file's folder).
    model : FlexibleBodyModel
        The model truncated to :attr:`n_modes` modes.
    n_modes_available : int
        Number of modes in the model file.
    duration : float
        Simulated time span from t = 0 [time].
    motion_stiffness : bool
        Primary theory: ``True`` present theory, ``False`` conventional.
    compare : bool
        Run both theories.
    damping_ratio : float
        Modal damping ratio ζ ≥ 0 applied to every mode.
    motion_type : str
        One of :data:`MOTION_TYPES`.
    motion : SpinUp, ConstantRates or TabulatedMotion
        Prescribed motion of B (``state(t) -> FrameState``).
    motion_file : Path or None
        The motion table file when ``type = "table"`` names one.
    integrator : IntegratorSettings
    points : tuple of OutputPoint
    source : str
        The scene file's text as read (stored with the results for provenance).
    spec_path : Path or None
        ``[scene] spec``: the preprocess spec the model is built from (absolute),
        used by ``scripts/pipeline.py`` and the full-order reference; optional.
    fidelity : str
        ``"manual"`` (default: the spec as written) or ``"auto"`` (the pipeline
        chooses load sets, modes, static correction, mesh and step,
        ``preprocess.fidelity``).
    tolerance : float
        Target relative accuracy for ``fidelity = "auto"`` (default 0.01).
    second_order : bool
        ``[output] second_order`` (default True): add the second-order
        (foreshortening) displacement ``−½ qᵀ S_P,e q`` to the point outputs
        where the model holds the point's matrices (:mod:`dynamics.second_order`).
    """

    path: Path
    name: str
    model_path: Path
    model: FlexibleBodyModel
    n_modes_available: int
    duration: float
    motion_stiffness: bool
    compare: bool
    damping_ratio: float
    motion_type: str
    motion: SpinUp | ConstantRates | TabulatedMotion
    motion_file: Path | None
    integrator: IntegratorSettings
    points: tuple[OutputPoint, ...]
    source: str = ""
    spec_path: Path | None = None
    fidelity: str = "manual"
    tolerance: float = 0.01
    second_order: bool = True

    @property
    def n_modes(self) -> int:
        """Number of modes simulated."""
        return self.model.n_modes

    @property
    def primary_theory(self) -> str:
        """:data:`THEORY_PRESENT` if ``motion_stiffness`` else :data:`THEORY_CONVENTIONAL`."""
        return THEORY_PRESENT if self.motion_stiffness else THEORY_CONVENTIONAL

    @property
    def theories(self) -> tuple[str, ...]:
        """Theories to run, primary first (both when ``compare``)."""
        primary = self.primary_theory
        if not self.compare:
            return (primary,)
        other = THEORY_CONVENTIONAL if primary == THEORY_PRESENT else THEORY_PRESENT
        return (primary, other)


def nearest_node(nodes: np.ndarray, position: np.ndarray) -> tuple[int, float]:
    """Index of the node nearest to ``position`` and its distance.

    Parameters
    ----------
    nodes : (n, 3) ndarray
        Node coordinates [length].
    position : (3,) ndarray
        Query point [length].

    Returns
    -------
    (index, distance) : tuple of int and float
        Lowest index among equally near nodes; distance in [length].
    """
    dist = np.linalg.norm(
        np.asarray(nodes, dtype=float) - np.asarray(position, dtype=float), axis=1
    )
    index = int(np.argmin(dist))
    return index, float(dist[index])


# ------------------------------------------------------------- validation
class _Table:
    """Typed, located access to one TOML table of a scene file."""

    def __init__(self, file: Path, where: str, data: object, allowed: tuple[str, ...]):
        self.file = file
        self.where = where
        if not isinstance(data, Mapping):
            raise self.error(
                None,
                f"must be a table, got {type(data).__name__}",
                f"write it as a `{where}` table header followed by key = value lines",
            )
        self.data = data
        for key in data:
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1)
                hint = f"did you mean {close[0]!r}? " if close else ""
                raise self.error(
                    key,
                    "unknown key",
                    f"{hint}allowed keys here: {', '.join(allowed)}",
                )

    def error(self, key: str | None, problem: str, fix: str) -> SceneError:
        """A SceneError located at this table (and ``key``)."""
        loc = self.where if key is None else f"{self.where} {key}"
        return SceneError(f"scene file {self.file}: {loc}: {problem}; fix: {fix}")

    def has(self, key: str) -> bool:
        return key in self.data

    def _require(self, key: str, example: str) -> object:
        if key not in self.data:
            raise self.error(key, "missing required key", f"add `{key} = {example}`")
        return self.data[key]

    def string(self, key: str, *, example: str, default: str | None = None) -> str:
        value = self._require(key, example) if default is None else self.data.get(key, default)
        if not isinstance(value, str):
            raise self.error(
                key, f"must be a string, got {_describe(value)}", f"write {key} = {example}"
            )
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.data.get(key, default)
        if not isinstance(value, bool):
            raise self.error(
                key,
                f"must be true or false, got {_describe(value)}",
                f"write {key} = {str(default).lower()}",
            )
        return value

    def number(
        self,
        key: str,
        *,
        example: str,
        default: float | None = None,
        required: bool = False,
        minimum: float | None = None,
        maximum: float | None = None,
        strictly_positive: bool = False,
    ) -> float | None:
        if key not in self.data:
            if required:
                raise self.error(key, "missing required key", f"add `{key} = {example}`")
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(
                key, f"must be a number, got {_describe(value)}", f"write {key} = {example}"
            )
        value = float(value)
        if strictly_positive and not value > 0.0:
            raise self.error(key, f"must be > 0, got {value!r}", f"write {key} = {example}")
        if minimum is not None and value < minimum:
            raise self.error(
                key, f"must be ≥ {minimum!r}, got {value!r}", f"write {key} = {example}"
            )
        if maximum is not None and value > maximum:
            raise self.error(
                key, f"must be ≤ {maximum!r}, got {value!r}", f"write {key} = {example}"
            )
        return value

    def integer(self, key: str, *, example: str) -> int | None:
        if key not in self.data:
            return None
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(
                key, f"must be a whole number, got {_describe(value)}", f"write {key} = {example}"
            )
        return int(value)

    def vector3(
        self, key: str, *, example: str, default: tuple[float, ...] | None = None
    ) -> np.ndarray:
        if key not in self.data:
            if default is None:
                raise self.error(key, "missing required key", f"add `{key} = {example}`")
            return np.array(default, dtype=float)
        value = self.data[key]
        if not (isinstance(value, list) and len(value) == 3 and all(_is_number(v) for v in value)):
            raise self.error(
                key,
                f"must be a list of 3 numbers, got {_describe(value)}",
                f"write {key} = {example}",
            )
        return np.array(value, dtype=float)

    def number_list(self, key: str, *, example: str) -> np.ndarray:
        value = self._require(key, example)
        if not (isinstance(value, list) and value and all(_is_number(v) for v in value)):
            raise self.error(
                key,
                f"must be a list of numbers, got {_describe(value)}",
                f"write {key} = {example}",
            )
        return np.array(value, dtype=float)

    def rows3(self, key: str, *, n_rows: int, example: str) -> np.ndarray:
        value = self._require(key, example)
        ok = (
            isinstance(value, list)
            and len(value) == n_rows
            and all(
                isinstance(r, list) and len(r) == 3 and all(_is_number(v) for v in r) for r in value
            )
        )
        if not ok:
            raise self.error(
                key,
                f"must be a list of {n_rows} rows of 3 numbers (one row per entry of t), "
                f"got {_describe(value)}",
                f"write {key} = {example}",
            )
        return np.array(value, dtype=float)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _describe(value: object) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def _find_non_finite(value: object, where: str = "") -> str | None:
    """Location (``[section] key[i]...``) of the first NaN/Inf inside parsed TOML."""
    if isinstance(value, float) and not math.isfinite(value):
        return where
    if isinstance(value, Mapping):
        for key, item in value.items():
            if not where:
                inner = f"[{key}]"
            elif where.endswith("]") and " " not in where and where.startswith("["):
                inner = f"{where} {key}"
            else:
                inner = f"{where}.{key}"
            found = _find_non_finite(item, inner)
            if found:
                return found
    elif isinstance(value, list):
        for i, item in enumerate(value):
            found = _find_non_finite(item, f"{where}[{i}]")
            if found:
                return found
    return None


# ---------------------------------------------------------------- sections
def _read_toml(path: Path) -> tuple[dict, str]:
    if not path.is_file():
        raise SceneError(
            f"scene file {path} does not exist; fix: check the path (or create the scene)"
        )
    try:
        text = path.read_bytes().decode("utf-8")
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(
            f"scene file {path}: not valid TOML ({exc}); fix: correct the syntax there"
        ) from exc
    except UnicodeDecodeError as exc:
        raise SceneError(
            f"scene file {path}: not UTF-8 text ({exc}); fix: save it as UTF-8"
        ) from exc
    bad = _find_non_finite(data)
    if bad:
        raise SceneError(
            f"scene file {path}: {bad}: NaN or Inf is not allowed; fix: give a finite number"
        )
    for section in data:
        if section not in _SECTIONS:
            close = difflib.get_close_matches(section, _SECTIONS, n=1)
            hint = f"did you mean [{close[0]}]? " if close else ""
            raise SceneError(
                f"scene file {path}: unknown section or top-level key {section!r}; fix: {hint}"
                f"allowed sections: {', '.join(f'[{s}]' for s in _SECTIONS)}"
            )
    for section in ("scene", "motion"):
        if section not in data:
            raise SceneError(
                f"scene file {path}: missing required section [{section}]; fix: add it "
                "(see docs/scene-format.md)"
            )
    return data, text


def _spec_path(table: _Table, scene_dir: Path) -> Path | None:
    if "spec" not in table.data:
        return None
    given = table.string("spec", example='"../meshes/cantilever.toml"')
    return (scene_dir / given).resolve()


def _load_model(
    table: _Table, scene_dir: Path, spec_path: Path | None = None
) -> tuple[Path, FlexibleBodyModel]:
    given = table.string("model", example='"../out/model.h5"')
    model_path = (scene_dir / given).resolve()
    if not model_path.is_file():
        spec = spec_path if spec_path is not None else "SPEC.toml"
        raise table.error(
            "model",
            f"model file {model_path} does not exist (path {given!r} is relative to the scene "
            f"file's folder {scene_dir})",
            f"build it with `python -m preprocess {spec} -o {model_path}` (or run the scene "
            f"through `python scripts/pipeline.py {table.file}`), or correct the path",
        )
    try:
        return model_path, read_model(model_path)
    except ModelFileError as exc:
        raise ModelFileError(f"scene file {table.file}: [scene] model: {exc}") from exc


def _truncate(table: _Table, model: FlexibleBodyModel) -> FlexibleBodyModel:
    n_modes = table.integer("n_modes", example=str(model.n_modes))
    if n_modes is None:
        return model
    if not 1 <= n_modes <= model.n_modes:
        raise table.error(
            "n_modes",
            f"{n_modes} is out of range: the model has {model.n_modes} modes",
            f"choose 1..{model.n_modes} or remove the key to keep all modes",
        )
    try:
        return model.truncated(n_modes)
    except ModelFileError as exc:
        raise table.error("n_modes", str(exc), "change n_modes as suggested") from exc


def _read_table_file(motion: _Table, path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Columns t, v, ω of a motion table CSV (``#`` starts a comment line)."""

    def fail(problem: str, fix: str) -> SceneError:
        return motion.error("file", f"motion table {path}: {problem}", fix)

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
    header_fix = f"the first line must be the header {','.join(TABLE_COLUMNS)}"
    if not rows:
        raise fail("file is empty", header_fix)
    lineno, header = rows[0]
    if tuple(c.strip() for c in header) != TABLE_COLUMNS:
        raise fail(f"line {lineno}: header is {','.join(c.strip() for c in header)!r}", header_fix)
    values = np.empty((len(rows) - 1, len(TABLE_COLUMNS)))
    for i, (lineno, row) in enumerate(rows[1:]):
        if len(row) != len(TABLE_COLUMNS):
            raise fail(
                f"line {lineno}: has {len(row)} fields, expected {len(TABLE_COLUMNS)}",
                "give one value for each of " + ",".join(TABLE_COLUMNS),
            )
        for j, (column, cell) in enumerate(zip(TABLE_COLUMNS, row, strict=True)):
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
    line_numbers = [lineno for lineno, _ in rows[1:]]
    bad = np.nonzero(np.diff(values[:, 0]) <= 0.0)[0]
    if bad.size:
        k = int(bad[0])
        raise fail(
            f"time must increase strictly, but line {line_numbers[k + 1]} has "
            f"t = {values[k + 1, 0]!r} after t = {values[k, 0]!r} on line {line_numbers[k]}",
            "sort the rows by t and remove duplicate times",
        )
    return values[:, 0], values[:, 1:4], values[:, 4:7]


def _motion(data: Mapping, file: Path, scene_dir: Path):
    raw = data["motion"]
    if isinstance(raw, Mapping):
        kind = raw.get("type")
        if kind not in MOTION_TYPES:
            problem = "missing required key" if kind is None else f"{kind!r} is not a motion type"
            raise SceneError(
                f"scene file {file}: [motion] type: {problem}; fix: write type = one of "
                + ", ".join(repr(t) for t in MOTION_TYPES)
            )
        allowed = _MOTION_KEYS[kind]
    else:
        allowed = ("type",)
    table = _Table(file, "[motion]", raw, allowed)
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
                time, velocity, angular_velocity = _read_table_file(table, source)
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
            motion = TabulatedMotion(
                time=time, velocity=velocity, angular_velocity=angular_velocity
            )
    except SceneError as exc:
        if str(exc).startswith(f"scene file {file}"):
            raise
        where = f"motion table {source}" if source is not None else "[motion]"
        raise SceneError(
            f"scene file {file}: {where}: {exc}; fix: correct the motion data there"
        ) from exc
    return kind, motion, source


def _integrator(data: Mapping, file: Path, duration: float) -> IntegratorSettings:
    table = _Table(file, "[integrator]", data.get("integrator", {}), _INTEGRATOR_KEYS)
    defaults = IntegratorSettings()
    given = table.string("method", example='"generalized-alpha"', default=defaults.method)
    canonical = {m.lower(): m for m in INTEGRATOR_METHODS}
    if given.lower() not in canonical:
        raise table.error(
            "method",
            f"{given!r} is not a supported method",
            f"write method = one of {', '.join(repr(m) for m in INTEGRATOR_METHODS)}",
        )
    dt = table.number("dt", example="0.01", strictly_positive=True, maximum=duration)
    output_interval = table.number(
        "output_interval", example="0.05", strictly_positive=True, maximum=duration
    )
    return IntegratorSettings(
        method=canonical[given.lower()],
        dt=dt,
        rho_inf=table.number(
            "rho_inf", example="0.9", default=defaults.rho_inf, minimum=0.0, maximum=1.0
        ),
        rtol=table.number("rtol", example="1e-8", default=defaults.rtol, strictly_positive=True),
        atol=table.number("atol", example="1e-10", default=defaults.atol, strictly_positive=True),
        output_interval=output_interval,
    )


def _raw_points(data: Mapping, file: Path) -> list:
    """The ``[[output.points]]`` tables, checked to be an array of tables."""
    output = _Table(file, "[output]", data.get("output", {}), _OUTPUT_KEYS)
    raw = output.data.get("points", [])
    if not (isinstance(raw, list) and all(isinstance(p, Mapping) for p in raw)):
        raise output.error(
            "points",
            f"must be an array of tables, got {_describe(raw)}",
            'write one [[output.points]] table per point, with name = "tip" and '
            "position = [x, y, z]",
        )
    return raw


def _points(data: Mapping, file: Path, model: FlexibleBodyModel) -> tuple[OutputPoint, ...]:
    raw = _raw_points(data, file)
    points: list[OutputPoint] = []
    seen: dict[str, int] = {}
    for i, entry in enumerate(raw, start=1):
        table = _Table(file, f"[[output.points]] #{i}", entry, _POINT_KEYS)
        name = table.string("name", example='"tip"')
        if not _IDENTIFIER.match(name):
            raise table.error(
                "name",
                f"{name!r} is not an identifier",
                'use letters, digits and underscores, not starting with a digit (e.g. "tip")',
            )
        if name in seen:
            raise table.error(
                "name",
                f"{name!r} is already used by point #{seen[name]}",
                "give every output point a different name",
            )
        seen[name] = i
        position = table.vector3("position", example="[1.0, 0.0, 0.0]")
        index, distance = nearest_node(model.nodes, position)
        points.append(
            OutputPoint(
                name=name,
                requested_position=position,
                node_index=index,
                node_position=model.nodes[index].copy(),
                distance=distance,
            )
        )
    return tuple(points)


def load_scene_point_positions(path: str | Path) -> np.ndarray:
    """The requested positions of a scene's output points (the model file is not read).

    Used by the preprocessor to compute the points' second-order matrices.

    Returns
    -------
    (p, 3) array [length]
    """
    file = Path(path).resolve()
    data, _ = _read_toml(file)
    raw = _raw_points(data, file)
    positions = [
        _Table(file, f"[[output.points]] #{i}", entry, _POINT_KEYS).vector3(
            "position", example="[1.0, 0.0, 0.0]"
        )
        for i, entry in enumerate(raw, start=1)
    ]
    return np.array(positions, dtype=float).reshape(-1, 3)


def load_scene_motion(path: str | Path):
    """Only the prescribed motion and duration of a scene (the model file is not read).

    Used to decide which load sets a model must hold before it is built.

    Returns
    -------
    (motion, duration)
    """
    file = Path(path).resolve()
    data, _ = _read_toml(file)
    table = _Table(file, "[scene]", data["scene"], _SCENE_KEYS)
    duration = table.number("duration", example="60.0", required=True, strictly_positive=True)
    _, motion, _ = _motion(data, file, file.parent)
    return motion, duration


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file.

    Parameters
    ----------
    path : str or Path
        The TOML scene file; relative paths inside it are relative to its folder.

    Returns
    -------
    Scene
        With the model read and truncated to ``n_modes``, the motion built and
        the output points snapped to their nearest nodes.

    Raises
    ------
    SceneError
        For any invalid content (unknown section/key, wrong type, NaN/Inf,
        missing key, missing model or table file, bad motion table, bad axis,
        ``n_modes`` out of range or splitting a repeated-frequency pair, bad or
        duplicated point names), naming the file, the key and the fix.
    ModelFileError
        If the model file exists but cannot be read as a flexbody model.
    """
    file = Path(path).resolve()
    data, source = _read_toml(file)
    scene_dir = file.parent
    table = _Table(file, "[scene]", data["scene"], _SCENE_KEYS)
    name = table.string("name", example='"my_scene"')
    if not name.strip():
        raise table.error("name", "must not be empty", 'write name = "my_scene"')
    duration = table.number("duration", example="60.0", required=True, strictly_positive=True)
    motion_stiffness = table.boolean("motion_stiffness", True)
    compare = table.boolean("compare", False)
    damping_ratio = table.number("damping_ratio", example="0.0", default=0.0, minimum=0.0)
    integrator = _integrator(data, file, duration)
    motion_type, motion, motion_file = _motion(data, file, scene_dir)
    spec_path = _spec_path(table, scene_dir)
    fidelity = table.string("fidelity", example='"auto"') if table.has("fidelity") else "manual"
    if fidelity not in ("manual", "auto"):
        raise table.error(
            "fidelity", f"{fidelity!r} is not a fidelity mode", 'use "manual" or "auto"'
        )
    tolerance = table.number("tolerance", example="0.01", default=0.01, strictly_positive=True)
    model_path, full_model = _load_model(table, scene_dir, spec_path)
    model = _truncate(table, full_model)
    points = _points(data, file, model)
    second_order = _Table(file, "[output]", data.get("output", {}), _OUTPUT_KEYS).boolean(
        "second_order", True
    )
    return Scene(
        path=file,
        name=name,
        model_path=model_path,
        model=model,
        n_modes_available=full_model.n_modes,
        duration=duration,
        motion_stiffness=motion_stiffness,
        compare=compare,
        damping_ratio=damping_ratio,
        motion_type=motion_type,
        motion=motion,
        motion_file=motion_file,
        integrator=integrator,
        points=points,
        source=source,
        spec_path=spec_path,
        fidelity=fidelity,
        tolerance=tolerance,
        second_order=second_order,
    )
