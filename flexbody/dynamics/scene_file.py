"""Scene files, read and validated without a model (TOML, ``docs/scene-format.md``).

:func:`load_scene_file` reads a scene strictly and returns a frozen
:class:`SceneFile`: name, duration, theories, damping, the prescribed motion of
B, the integrator settings, the requested output points, the model and spec
paths, ``fidelity`` and ``tolerance``, and a scene of several bodies' ``[[bodies]]``
entries (:mod:`flexbody.dynamics.bodies_file`) — everything a scene says, with no model
file needed (the builder, the full-order reference and ``flexbody run`` read
scenes before any model exists).  :mod:`flexbody.dynamics.scene` binds a scene file to a
model (truncation, point snapping, the time-step limit).

Every problem raises :class:`~flexbody.core.errors.SceneError` whose message names the
scene file (or the command-line option), the table and key, what is wrong and
how to fix it.  Command-line overrides go through the same checks
(:func:`override_integrator`).
"""

from __future__ import annotations

import dataclasses
import difflib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexbody.core.errors import SceneError

from .bodies_file import BodyRequest, bodies_from_scene
from .free_scene_file import FreeMotion, free_motion_from_scene
from .motion import ConstantRates, SpinUp, TabulatedMotion, warn_once
from .scene_motion import MOTION_TYPES, TABLE_COLUMNS, motion_from_scene
from .scene_toml import Table as _Table
from .scene_toml import describe as _describe
from .scene_toml import find_non_finite as _find_non_finite

try:  # Python ≥ 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10 with tomli installed
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = [
    "THEORY_PRESENT",
    "THEORY_CONVENTIONAL",
    "INTEGRATOR_METHODS",
    "MOTION_TYPES",
    "TABLE_COLUMNS",
    "IntegratorSettings",
    "PointRequest",
    "SceneFile",
    "load_scene_data",
    "load_scene_file",
    "load_scene_motion",
    "load_scene_point_positions",
    "override_integrator",
    "scene_file_from_data",
]

#: Theory with the motion-stiffness terms (the paper's solid curves).
THEORY_PRESENT = "present"
#: Theory without them (the paper's dashed "conventional" curves).
THEORY_CONVENTIONAL = "conventional"

#: Accepted ``[integrator] method`` values (matched case-insensitively):
#: generalized-α for prescribed motion, the implicit midpoint rule for free motion.
INTEGRATOR_METHODS: tuple[str, ...] = (
    "generalized-alpha",
    "implicit-midpoint",
    "RK45",
    "DOP853",
    "Radau",
    "BDF",
    "LSODA",
)

_SECTIONS = ("scene", "motion", "integrator", "output", "hub", "loads", "bodies")
#: Sections only a free scene ([motion] type = "free") may have.
_FREE_SECTIONS = ("hub", "loads")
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
        ``None`` lets the engine choose (the rule of :mod:`flexbody.dynamics.step_limit`).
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
class PointRequest:
    """An output point as the scene asks for it (snapped to a node by the binding).

    Attributes
    ----------
    name : str
        Identifier (letters, digits, underscore; not starting with a digit).
    position : (3,) ndarray
        Requested position, B components [length].
    """

    name: str
    position: np.ndarray


@dataclass(frozen=True, eq=False)
class SceneFile:
    """A validated scene file; no model is read.

    Attributes
    ----------
    path : Path
        The scene file (absolute).
    name : str
        ``[scene] name``.
    model_path : Path
        ``[scene] model`` (absolute; given relative to the scene file's folder);
        it need not exist yet.
    duration : float
        Simulated time span from t = 0 [time].
    n_modes : int or None
        ``[scene] n_modes`` (``None``: all modes of the model).
    motion_stiffness : bool
        Primary theory: ``True`` present theory, ``False`` conventional.
    compare : bool
        Run both theories.
    damping_ratio : float
        Modal damping ratio ζ ≥ 0 applied to every mode.
    motion_type : str
        One of :data:`MOTION_TYPES`.
    motion : SpinUp, ConstantRates, TabulatedMotion or FreeMotion
        Prescribed motion of B (``state(t) -> FrameState``), or with ``type = "free"``
        the free motion's holds, initial state, hub and loads
        (:class:`~flexbody.dynamics.free_scene_file.FreeMotion`).
    motion_file : Path or None
        The motion table file when ``type = "table"`` names one (a free scene's
        ``prescribed`` table).
    integrator : IntegratorSettings
    points : tuple of PointRequest
    source : str
        The scene file's text as read (stored with the results for provenance).
    spec_path : Path or None
        ``[scene] spec``: the preprocess spec the model is built from (absolute).
    fidelity : str
        ``"manual"`` (default: the spec as written) or ``"auto"``.
    tolerance : float
        Target relative accuracy for ``fidelity = "auto"`` (default 0.01).
    second_order : bool
        ``[output] second_order`` (default True): add the second-order
        (foreshortening) displacement ``−½ qᵀ S_P,e q`` to the point outputs
        where the model holds the point's matrices (:mod:`flexbody.dynamics.second_order`).
    overrides : frozenset of str
        ``[integrator]`` keys set from the command line (``{"dt"}`` after ``--dt``).
    bodies : tuple of BodyRequest
        The ``[[bodies]]`` entries (several flexible bodies on one hub,
        :mod:`flexbody.dynamics.bodies_file`); empty for a one-body scene.  With bodies,
        ``model_path`` is the first body's model, ``spec_path`` is None and ``points`` is
        empty (each body holds its own).
    """

    path: Path
    name: str
    model_path: Path
    duration: float
    n_modes: int | None
    motion_stiffness: bool
    compare: bool
    damping_ratio: float
    motion_type: str
    motion: SpinUp | ConstantRates | TabulatedMotion | FreeMotion
    motion_file: Path | None
    integrator: IntegratorSettings
    points: tuple[PointRequest, ...]
    source: str = ""
    spec_path: Path | None = None
    fidelity: str = "manual"
    tolerance: float = 0.01
    second_order: bool = True
    overrides: frozenset[str] = frozenset()
    bodies: tuple[BodyRequest, ...] = ()

    @property
    def has_bodies(self) -> bool:
        """True for a scene with ``[[bodies]]`` (several bodies on one hub)."""
        return bool(self.bodies)

    @property
    def is_free(self) -> bool:
        """True for ``[motion] type = "free"`` (B's motion an unknown of the run)."""
        return self.motion_type == "free"

    @property
    def input_files(self) -> tuple[Path, ...]:
        """Every table file the scene reads (motion table, a free scene's load tables)."""
        if self.is_free:
            return self.motion.files
        return () if self.motion_file is None else (self.motion_file,)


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


def _integrator(
    data: Mapping, file: Path, duration: float, free: bool = False
) -> IntegratorSettings:
    table = _Table(file, "[integrator]", data.get("integrator", {}), _INTEGRATOR_KEYS)
    defaults = IntegratorSettings()
    fixed_step = "implicit-midpoint" if free else "generalized-alpha"
    given = table.string("method", example=f'"{fixed_step}"', default=fixed_step)
    canonical = {m.lower(): m for m in INTEGRATOR_METHODS}
    other = "generalized-alpha" if free else "implicit-midpoint"
    allowed = [m for m in INTEGRATOR_METHODS if m != other]
    if given.lower() not in canonical:
        raise table.error(
            "method",
            f"{given!r} is not a supported method",
            f"write method = one of {', '.join(repr(m) for m in allowed)}",
        )
    if canonical[given.lower()] == other:
        kind = 'a free scene ([motion] type = "free")' if free else "a prescribed motion"
        why = (
            "generalized-α integrates the linear modal equations of a prescribed motion"
            if free
            else "the implicit midpoint rule integrates free motion"
        )
        raise table.error(
            "method",
            f"{given!r} does not integrate {kind}: {why}",
            f"write method = one of {', '.join(repr(m) for m in allowed)}",
        )
    if free and table.has("rho_inf"):
        raise table.error(
            "rho_inf",
            "belongs to generalized-α; a free scene's implicit midpoint rule has no "
            "numerical damping (it keeps energy and momenta)",
            "remove rho_inf",
        )
    dt = _checked_dt(table, duration)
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


def _checked_dt(table: _Table, duration: float) -> float | None:
    """``dt`` of ``table``: > 0 and at most the duration (at least one step)."""
    return table.number(
        "dt", example=f"{duration / 1000:.3g}", strictly_positive=True, maximum=duration
    )


class _OptionTable(_Table):
    """A _Table over command-line overrides: messages name the option, not the file."""

    def __init__(self, file: Path, data: Mapping):
        super().__init__(file, "[integrator]", data, _INTEGRATOR_KEYS)

    def error(self, key: str | None, problem: str, fix: str) -> SceneError:
        option = f"--{key.replace('_', '-')}" if key else "option"
        fix = fix.replace(f"write {key} = ", f"give {option} ")
        return SceneError(
            f"{option} (overrides [integrator] {key} of scene file {self.file}): {problem}; "
            f"fix: {fix}"
        )


def override_integrator(scene: SceneFile, *, dt: float | None = None) -> SceneFile:
    """``scene`` with command-line integrator overrides, validated like the file's keys.

    Parameters
    ----------
    scene : SceneFile
    dt : float, optional
        ``--dt``: the same rule as ``[integrator] dt`` (> 0, ≤ ``[scene] duration``).

    Raises
    ------
    SceneError
        Naming the option and the rule it breaks.
    """
    if dt is None:
        return scene
    table = _OptionTable(scene.path, {"dt": dt})
    checked = _checked_dt(table, scene.duration)
    return dataclasses.replace(
        scene,
        integrator=dataclasses.replace(scene.integrator, dt=checked),
        overrides=scene.overrides | {"dt"},
    )


def _output(data: Mapping, file: Path) -> _Table:
    return _Table(file, "[output]", data.get("output", {}), _OUTPUT_KEYS)


def _points(data: Mapping, file: Path) -> tuple[PointRequest, ...]:
    output = _output(data, file)
    raw = output.data.get("points", [])
    if not (isinstance(raw, list) and all(isinstance(p, Mapping) for p in raw)):
        raise output.error(
            "points",
            f"must be an array of tables, got {_describe(raw)}",
            'write one [[output.points]] table per point, with name = "tip" and '
            "position = [x, y, z]",
        )
    return _read_points(raw, file, lambda i: f"[[output.points]] #{i}", {})


def _body_points(raw: object, file: Path, where: str, seen: dict[str, str]):
    """A body's ``[[bodies.output.points]]`` (names unique across bodies through ``seen``)."""
    if not (isinstance(raw, list) and all(isinstance(p, Mapping) for p in raw)):
        raise SceneError(
            f"scene file {file}: {where} output points: must be an array of tables, got "
            f"{_describe(raw)}; fix: write one [[bodies.output.points]] table per point, with "
            'name = "tip" and position = [x, y, z], after its [[bodies]] entry'
        )
    return _read_points(raw, file, lambda i: f"[[bodies.output.points]] #{i} of {where}", seen)


def _read_points(
    raw: list, file: Path, label_of: Callable[[int], str], seen: dict[str, str]
) -> tuple[PointRequest, ...]:
    """Output points from ``raw`` (a list of tables); names unique against ``seen``
    (name → where it was first used)."""
    points: list[PointRequest] = []
    for i, entry in enumerate(raw, start=1):
        label = label_of(i)
        table = _Table(file, label, entry, _POINT_KEYS)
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
                f"{name!r} is already used by {seen[name]}",
                "give every output point a different name",
            )
        seen[name] = label.replace("[[output.points]] #", "point #")
        points.append(PointRequest(name, table.vector3("position", example="[1.0, 0.0, 0.0]")))
    return tuple(points)


def _refuse_single_body_keys(table: _Table, data: Mapping, file: Path) -> None:
    """With ``[[bodies]]`` the one-body keys belong to each body: refuse them at the top."""
    for key in ("model", "spec", "n_modes"):
        if table.has(key):
            raise table.error(
                key,
                "belongs to each [[bodies]] entry in a scene with [[bodies]]",
                f"move {key} into the [[bodies]] entries (each body has its own)",
            )
    if table.has("fidelity") and data["scene"].get("fidelity") == "auto":
        raise table.error(
            "fidelity",
            '"auto" chooses one body\'s model for the scene; a scene with [[bodies]] has several',
            'use fidelity = "manual" (each body is built from its spec as written)',
        )
    output = data.get("output", {})
    if isinstance(output, Mapping) and "points" in output:
        raise SceneError(
            f"scene file {file}: [[output.points]]: a scene with [[bodies]] gives each body's "
            "points in the body's own frame; fix: move each point into a "
            "[[bodies.output.points]] table after its body's [[bodies]] entry"
        )


def load_scene_file(path: str | Path) -> SceneFile:
    """Read and validate a scene file; no model is read.

    Parameters
    ----------
    path : str or Path
        The TOML scene file; relative paths inside it are relative to its folder.

    Raises
    ------
    SceneError
        For any invalid content (unknown section/key, wrong type, NaN/Inf,
        missing key, missing table file, bad motion table, bad axis, bad or
        duplicated point names), naming the file, the key and the fix.
    """
    file, data, source = load_scene_data(path)
    return scene_file_from_data(file, data, source)


def load_scene_data(path: str | Path) -> tuple[Path, dict, str]:
    """A scene file's parsed TOML, checked as far as it can be without reading its keys.

    Returns
    -------
    (file, data, source)
        The absolute path, the parsed tables (NaN/Inf, unknown sections and missing
        required sections already refused) and the file's text.
    """
    file = Path(path).resolve()
    data, source = _read_toml(file)
    return file, data, source


def scene_file_from_data(file: Path, data: Mapping, source: str = "") -> SceneFile:
    """Validate parsed scene tables (:func:`load_scene_data`) as :func:`load_scene_file` does.

    Used where a scene's tables are rewritten before they are read (the grid points of
    :mod:`flexbody.dynamics.sweep`): every key is checked exactly as in a scene file,
    and messages name ``file``.
    """
    bad = _find_non_finite(data)
    if bad:
        raise SceneError(
            f"scene file {file}: {bad}: NaN or Inf is not allowed; fix: give a finite number"
        )
    scene_dir = file.parent
    table = _Table(file, "[scene]", data["scene"], _SCENE_KEYS)
    bodies = bodies_from_scene(data, file, scene_dir, _body_points)
    if bodies:
        _refuse_single_body_keys(table, data, file)
    name = table.string("name", example='"my_scene"')
    if not name.strip():
        raise table.error("name", "must not be empty", 'write name = "my_scene"')
    duration = table.number("duration", example="60.0", required=True, strictly_positive=True)
    motion_stiffness = table.boolean("motion_stiffness", True)
    compare = table.boolean("compare", False)
    damping_ratio = table.number("damping_ratio", example="0.0", default=0.0, minimum=0.0)
    if damping_ratio >= 1.0:
        warn_once(
            f"scene file {file}: [scene] damping_ratio = {damping_ratio:g} is ≥ 1: every mode "
            "is critically damped or overdamped (it creeps back instead of vibrating; a "
            "structure's modal damping is typically 0.001–0.05), which cuts the response; "
            "fix: give the ratio, not a percentage (2 % is 0.02), or leave it out (0)"
        )
    n_modes = table.integer("n_modes", example="6")
    fidelity = table.string("fidelity", example='"auto"') if table.has("fidelity") else "manual"
    if fidelity not in ("manual", "auto"):
        raise table.error(
            "fidelity", f"{fidelity!r} is not a fidelity mode", 'use "manual" or "auto"'
        )
    free = isinstance(data["motion"], Mapping) and data["motion"].get("type") == "free"
    integrator = _integrator(data, file, duration, free)
    if free:
        if fidelity == "auto":
            raise table.error(
                "fidelity",
                '"auto" chooses the model for B\'s motion, which a free scene ([motion] '
                'type = "free") knows only once it has run on a model',
                'use fidelity = "manual" (with a spec the model is built from it as written)',
            )
        motion = free_motion_from_scene(data, file, scene_dir, duration)
        motion_type, motion_file = "free", motion.prescribed_file
    else:
        for section in _FREE_SECTIONS:
            if section in data:
                where = "[hub]" if section == "hub" else "[[loads]]"
                raise SceneError(
                    f"scene file {file}: {where}: belongs to a free scene ([motion] type = "
                    f'"free"); with a prescribed motion the support supplies every load (the '
                    f"hub force and torque of the results); fix: remove {where}, or write "
                    '[motion] type = "free"'
                )
        motion_type, motion, motion_file = motion_from_scene(data, file, scene_dir)
    spec_path = _spec_path(table, scene_dir)
    tolerance = table.number(
        "tolerance", example="0.01", default=0.01, strictly_positive=True, maximum=0.5
    )
    if bodies:
        model_path = bodies[0].model_path
    else:
        model_path = (scene_dir / table.string("model", example='"../out/model.h5"')).resolve()
    return SceneFile(
        path=file,
        name=name,
        model_path=model_path,
        duration=duration,
        n_modes=n_modes,
        motion_stiffness=motion_stiffness,
        compare=compare,
        damping_ratio=damping_ratio,
        motion_type=motion_type,
        motion=motion,
        motion_file=motion_file,
        integrator=integrator,
        points=() if bodies else _points(data, file),
        source=source,
        spec_path=spec_path,
        fidelity=fidelity,
        tolerance=tolerance,
        second_order=_output(data, file).boolean("second_order", True),
        bodies=bodies,
    )


def load_scene_point_positions(path: str | Path) -> np.ndarray:
    """The requested positions of a scene's output points (the model file is not read).

    Used by the preprocessor to compute the points' second-order matrices.

    Returns
    -------
    (p, 3) array [length]
    """
    scene = load_scene_file(path)
    if scene.has_bodies:
        raise SceneError(
            f"scene file {scene.path}: [[bodies]]: each body has its own output points (in its "
            "own frame), not one list for a build; fix: let `flexbody run` build each body's "
            "model with its points, or give a one-body scene"
        )
    points = scene.points
    return np.array([p.position for p in points], dtype=float).reshape(-1, 3)


def load_scene_motion(path: str | Path):
    """Only the prescribed motion and duration of a scene (the model file is not read).

    Used to decide which load sets a model must hold before it is built.

    Returns
    -------
    (motion, duration)
    """
    scene = load_scene_file(path)
    return scene.motion, scene.duration
