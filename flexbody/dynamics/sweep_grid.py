"""The grid of a parameter sweep: ``--vary KEY=SPEC`` parsed, checked and applied.

A KEY is a scene key by its table path (``motion.final_rate``, ``scene.n_modes``,
``integrator.dt``, ...); a SPEC is

- ``start:stop:count`` — ``count`` values from ``start`` to ``stop``, both ends included;
- ``log:start:stop:count`` — the same, evenly spaced in the logarithm (same sign, ≠ 0);
- ``a,b,c`` — a list (numbers, ``true``/``false`` or words);
- ``[a,b,c];[d,e,f]`` — a list of vectors (``motion.axis``).

Negative numbers are written as they are (``motion.final_rate=-10:10:21``).  The grid is
the product of the keys, the last key varying fastest.  A grid point is applied by
rewriting the scene's parsed TOML tables (:func:`apply_point`) and validating them with
:func:`flexbody.dynamics.scene_file.scene_file_from_data`, so every value is checked
exactly as the key in a scene file would be.  A grid that would run one point twice is
refused: two values the scene reads as one (``4`` and ``4.0``, parallel spin axes;
:func:`parse_vary`) and a key that changes nothing at a point (``rtol`` under
generalized-α, ...; :func:`ineffective_reason`, checked by :func:`apply_point`).  Every
refusal is one :class:`~flexbody.core.errors.SceneError` line: what, where (the option),
how to fix.
"""

from __future__ import annotations

import copy
import difflib
import itertools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from flexbody.core.errors import SceneError

from .scene_file import _INTEGRATOR_KEYS, _SCENE_KEYS, INTEGRATOR_METHODS
from .scene_motion import _MOTION_KEYS
from .step_limit import FIXED_STEP_METHODS

__all__ = [
    "MAX_COUNT",
    "MAX_POINTS",
    "NEEDS_ANOTHER_MODEL",
    "NOT_SWEPT",
    "Vary",
    "apply_point",
    "grid_points",
    "grid_size",
    "ineffective_reason",
    "parse_vary",
    "sweepable_keys",
]

#: Most values one key may take (``count`` of a range, entries of a list).
MAX_COUNT = 10_000
#: Most points a grid may have (the product of the keys' counts).
MAX_POINTS = 100_000
#: Keys whose other values would need another model: refused, never rebuilt.
NEEDS_ANOTHER_MODEL = {
    "scene.model": "another model file",
    "scene.spec": "another spec, i.e. another model",
    "scene.fidelity": 'another model (fidelity = "auto" chooses and builds one)',
}
#: Keys that are not parameters of a run.
NOT_SWEPT = {
    "scene.name": "it names the run, it is not a parameter",
    "motion.type": "it changes which keys the motion has; sweep the keys of one motion type",
    "motion.file": "a table file is data, not a parameter",
    "motion.t": "a motion table is data, not a parameter",
    "motion.velocity": "a motion table is data, not a parameter (constant rates, "
    'type = "constant", can vary it)',
    "motion.angular_velocity": "a motion table is data, not a parameter (constant rates, "
    'type = "constant", can vary it)',
    "output.points": "output points are not a parameter",
}
#: Vector keys the scene normalizes (their direction is the value).
_DIRECTION_KEYS = ("motion.axis",)
#: Keys whose words the scene file matches case-insensitively.
_CASELESS_KEYS = ("integrator.method",)
#: Keys of NOT_SWEPT that are parameters of constant rates (``type = "constant"``).
_CONSTANT_RATE_KEYS = ("motion.velocity", "motion.angular_velocity")
_INTEGER_KEYS = ("scene.n_modes",)
_NUMBER = r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
_NUMBER_RE = re.compile(rf"^{_NUMBER}$")
_VECTOR_RE = re.compile(r"^\[([^\[\]]*)\]$")


@dataclass(frozen=True)
class Vary:
    """One ``--vary KEY=SPEC``: the key and its values.

    Attributes
    ----------
    key : str
        ``table.key`` (e.g. ``motion.final_rate``).
    values : tuple
        The values in order: floats, ints, bools, strings or 3-lists of floats.
    spec : str
        The SPEC as given (for messages).
    """

    key: str
    values: tuple
    spec: str

    @property
    def table(self) -> str:
        return self.key.split(".", 1)[0]

    @property
    def name(self) -> str:
        return self.key.split(".", 1)[1]

    @property
    def numeric(self) -> bool:
        """True when every value is a number (a map axis)."""
        return all(isinstance(v, int | float) and not isinstance(v, bool) for v in self.values)


def sweepable_keys(motion_type: str | None) -> tuple[str, ...]:
    """Every ``table.key`` a scene with this motion type has (refused ones included)."""
    motion = _MOTION_KEYS.get(motion_type or "", ())
    return (
        tuple(f"scene.{k}" for k in _SCENE_KEYS)
        + tuple(f"motion.{k}" for k in motion)
        + tuple(f"integrator.{k}" for k in _INTEGRATOR_KEYS)
        + ("output.second_order", "output.points")
    )


def _fail(text: str, problem: str, fix: str) -> SceneError:
    return SceneError(f"--vary {text}: {problem}; fix: {fix}")


def _check_key(text: str, key: str, motion_type: str | None) -> None:
    known = sweepable_keys(motion_type)
    if key not in known:
        close = difflib.get_close_matches(key, known, n=1, cutoff=0.5)
        hint = f"did you mean {close[0]}? " if close else ""
        allowed = [k for k in known if k not in NEEDS_ANOTHER_MODEL and k not in NOT_SWEPT]
        kind = f" with a {motion_type!r} motion" if motion_type else ""
        raise _fail(
            text,
            f"{key!r} is not a key of a scene{kind}",
            f"{hint}keys that can be varied: {', '.join(allowed)}",
        )
    if key in NEEDS_ANOTHER_MODEL:
        raise _fail(
            text,
            f"{key} would need {NEEDS_ANOTHER_MODEL[key]}; a sweep runs one model and never "
            "rebuilds it",
            "build each model and sweep each one (`flexbody build SPEC -o MODEL`, then "
            "`flexbody sweep` on a scene naming it)",
        )
    if key in NOT_SWEPT and not (key in _CONSTANT_RATE_KEYS and motion_type == "constant"):
        raise _fail(text, f"{key} cannot be varied: {NOT_SWEPT[key]}", "vary another key")


def _number(text: str, token: str, what: str) -> float:
    token = token.strip()
    if not _NUMBER_RE.match(token):
        raise _fail(
            text, f"{what} {token!r} is not a number", "write numbers such as 4, -2.5, 1e-3"
        )
    return float(token)


def _count(text: str, token: str, estimate: str) -> int:
    token = token.strip()
    if not re.fullmatch(r"[-+]?\d+", token):
        raise _fail(text, f"count {token!r} is not a whole number", "write e.g. start:stop:21")
    count = int(token)
    if count < 1:
        raise _fail(text, f"count {count} gives no value", "give a count of at least 1")
    if count > MAX_COUNT:
        raise _fail(
            text,
            f"count {count} is above the maximum {MAX_COUNT} values per key{estimate}",
            f"give a count of at most {MAX_COUNT} (a coarser grid first, then a finer one "
            "where it matters)",
        )
    return count


def _range(text: str, parts: list[str], log: bool, estimate: str) -> list[float]:
    if len(parts) != 3:
        form = "log:start:stop:count" if log else "start:stop:count"
        raise _fail(
            text, f"a range has the form {form}", f"write e.g. {form.replace('count', '21')}"
        )
    start = _number(text, parts[0], "start")
    stop = _number(text, parts[1], "stop")
    count = _count(text, parts[2], estimate)
    if count > 1 and start == stop:
        raise _fail(
            text,
            f"the range {start:g}..{stop:g} is empty (start = stop) but asks for {count} values",
            "give two different ends, or a count of 1",
        )
    if count == 1 and start != stop:
        raise _fail(
            text,
            f"a count of 1 cannot include both ends {start:g} and {stop:g}",
            f"give a count of at least 2, or the one value as a list ({start:g})",
        )
    if log:
        if start == 0 or stop == 0 or (start > 0) != (stop > 0):
            raise _fail(
                text,
                f"a log range needs two ends of the same sign, not zero (got {start:g}, {stop:g})",
                "use a linear range start:stop:count, or ends such as 0.1:10",
            )
        sign = 1.0 if start > 0 else -1.0
        values = sign * np.geomspace(abs(start), abs(stop), count)
    else:
        values = np.linspace(start, stop, count)
    return [float(v) for v in values]


def _scalar(token: str) -> object:
    token = token.strip()
    if _NUMBER_RE.match(token):
        return int(token) if re.fullmatch(r"[-+]?\d+", token) else float(token)
    if token in ("true", "false"):
        return token == "true"
    return token


def _vectors(text: str, spec: str) -> list[list[float]]:
    out = []
    for item in spec.split(";"):
        item = item.strip()
        match = _VECTOR_RE.match(item)
        if not match:
            raise _fail(
                text,
                f"{item!r} is not a vector [a,b,c]",
                "write vectors as [a,b,c];[d,e,f] (quote them in the shell)",
            )
        entries = [e for e in match.group(1).split(",")]
        out.append([_number(text, e, "vector entry") for e in entries])
    return out


def parse_vary(text: str, motion_type: str | None = None, *, estimate: str = "") -> Vary:
    """One ``KEY=SPEC`` option → :class:`Vary` (key checked against the scene's keys).

    Parameters
    ----------
    text : str
        The option's value, ``KEY=SPEC``.
    motion_type : str, optional
        The scene's ``[motion] type`` (which motion keys exist).
    estimate : str
        Appended to the refusal of a too large count (e.g. the estimated time).

    Raises
    ------
    SceneError
        One line naming the option: unknown key (the closest named), a key that would
        need another model or is no parameter, a malformed SPEC, an empty range, a
        count of 0 or above :data:`MAX_COUNT`, NaN/Inf, two values the scene reads as
        one (numbers by value, the method case-insensitively, a spin axis by its
        direction; both values named as written).
    """
    if "=" not in text:
        raise _fail(text, "no '=' between KEY and SPEC", "write --vary motion.final_rate=0:10:21")
    key, spec = (s.strip() for s in text.split("=", 1))
    if "." not in key:
        raise _fail(
            text,
            f"{key!r} is not a table path",
            "name the key with its table, e.g. motion.final_rate or scene.duration",
        )
    _check_key(text, key, motion_type)
    if not spec:
        raise _fail(
            text, "the SPEC is empty", "give start:stop:count, log:start:stop:count or a,b,c"
        )
    written = None  # the values as written, where the SPEC lists them
    if spec.startswith("["):
        values: list = _vectors(text, spec)
        written = [item.strip() for item in spec.split(";")]
    elif spec.startswith("log:"):
        values = _range(text, spec[4:].split(":"), True, estimate)
    elif ":" in spec:
        values = _range(text, spec.split(":"), False, estimate)
    else:
        items = spec.split(",")
        if any(not item.strip() for item in items):
            raise _fail(text, f"the list {spec!r} has an empty entry", "write a,b,c without gaps")
        values = [_scalar(item) for item in items]
        written = [item.strip() for item in items]
        if len(values) > MAX_COUNT:
            raise _fail(
                text,
                f"{len(values)} values are above the maximum {MAX_COUNT} per key{estimate}",
                f"give at most {MAX_COUNT}",
            )
    for value in values:
        flat = value if isinstance(value, list) else [value]
        if any(isinstance(v, float) and not math.isfinite(v) for v in flat):
            raise _fail(text, "NaN or Inf is not a value", "give finite numbers")
    if key in _INTEGER_KEYS:
        values = [int(v) if isinstance(v, float) and v.is_integer() else v for v in values]
    _refuse_repeats(text, key, values, written)
    return Vary(key=key, values=tuple(values), spec=spec)


def _show(value: object) -> str:
    """A value for a message (vectors as [a, b, c], booleans as true/false)."""
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:g}" for v in value) + "]"
    if isinstance(value, bool):
        return str(value).lower()
    return f"{value:g}" if isinstance(value, float) else str(value)


#: Two spin axes are one when their directions differ by at most this, entry by entry
#: (the round-off of normalizing them).
_DIRECTION_TOLERANCE = 1e-12


def _same_as(key: str, value: object) -> tuple:
    """What the scene makes of a value: equal for values that give one run.

    Numbers by their value (``4`` and ``4.0``), ``true``/``false`` apart from numbers,
    the method's name case-insensitively (the scene file matches it so), a spin-up's
    axis by its direction (:class:`~flexbody.dynamics.motion.SpinUp` normalizes it;
    ``("direction", unit vector)``, compared within :data:`_DIRECTION_TOLERANCE`), other
    vectors entry by entry.
    """
    if isinstance(value, bool):
        return ("bool", value)
    if isinstance(value, int | float):
        return ("number", float(value))
    if isinstance(value, list):
        entries = np.asarray(value, dtype=float)
        norm = float(np.linalg.norm(entries)) if entries.size == 3 else 0.0
        if key in _DIRECTION_KEYS and norm > 0.0 and math.isfinite(norm):
            return ("direction", entries / norm)
        return ("vector", *(float(v) for v in entries))
    if key in _CASELESS_KEYS:
        return ("word", str(value).lower())
    return ("word", str(value))


def _refuse_repeats(
    text: str, key: str, values: Sequence[object], written: Sequence[str] | None = None
) -> None:
    """Refuse two values of ``key`` that the scene takes for one (:func:`_same_as`);
    ``written``: the values as the SPEC writes them (for the message)."""
    shown = list(written) if written is not None else [_show(v) for v in values]
    first: dict[tuple, int] = {}
    units = np.full((len(values), 3), np.nan)  # the directions so far (NaN: none)
    for i, value in enumerate(values):
        same = _same_as(key, value)
        if same[0] == "direction":
            unit = units[i] = same[1]
            close = np.flatnonzero(
                np.max(np.abs(units[:i] - unit), axis=1, initial=0.0) <= _DIRECTION_TOLERANCE
            )
            if close.size == 0:
                continue
            earlier = int(close[0])
            axis = ", ".join(f"{v:.6g}" for v in unit + 0.0)
            why = f"one spin axis: the spin-up normalizes the axis, both are ({axis})"
        else:
            earlier = first.setdefault(same, i)
            if earlier == i:
                continue
            if shown[earlier] == shown[i]:
                why = "the same value given twice"
            else:
                why = f"one value written twice (the scene reads both as {_show(values[earlier])})"
        raise _fail(
            text,
            f"{key} values {shown[earlier]} and {shown[i]} are {why}: the grid would "
            "run the same point twice",
            "give each value once",
        )


def grid_size(varies: Sequence[Vary]) -> int:
    """Number of grid points: the product of the keys' counts."""
    return math.prod(len(v.values) for v in varies)


def grid_points(varies: Sequence[Vary]) -> Iterator[dict[str, object]]:
    """The grid points in order (the last key fastest): ``{key: value}`` each."""
    for combo in itertools.product(*(v.values for v in varies)):
        yield {v.key: value for v, value in zip(varies, combo, strict=True)}


def apply_point(data: Mapping, point: Mapping[str, object]) -> dict:
    """A copy of the scene's parsed tables with the point's values set (tables created
    where the scene has none, e.g. ``[integrator]``).

    Raises
    ------
    SceneError
        A varied key that changes nothing at this point (:func:`ineffective_reason`):
        the key, its value, why and the fix.
    """
    out = copy.deepcopy(dict(data))
    for key, value in point.items():
        table, name = key.split(".", 1)
        section = out.setdefault(table, {})
        if not isinstance(section, dict):  # the validation says what is wrong with it
            continue
        section[name] = list(value) if isinstance(value, list) else value
    _refuse_ineffective(out, point)
    return out


def _table(data: Mapping, name: str) -> Mapping:
    section = data.get(name, {})
    return section if isinstance(section, Mapping) else {}


def ineffective_reason(data: Mapping, key: str) -> tuple[str, str] | None:
    """Why another value of ``key`` gives no other run of the scene ``data``, or None.

    Decided from the scene's own tables (parsed TOML, the point's values written in) as
    ``flexbody run`` reads them (:mod:`flexbody.dynamics.scene_file`,
    :func:`flexbody.dynamics.simulate.simulate_prescribed`):

    - ``integrator.rtol``, ``integrator.atol`` under a fixed-step method
      (generalized-α, the implicit midpoint rule): the tolerances of the adaptive methods;
    - ``integrator.rho_inf`` under an adaptive method: generalized-α's damping (the step
      rule reads it as ρ∞ = 1 for every other method);
    - ``integrator.dt`` under an adaptive method with ``output_interval`` given: ``dt`` is
      then neither a step nor the output spacing;
    - ``scene.tolerance``: with ``fidelity = "manual"`` it builds no model and sets no
      step, only the thresholds of three verdicts; with ``"auto"`` another tolerance
      would need another model, which a sweep never builds;
    - ``scene.motion_stiffness`` with ``compare = true``: both theories run either way.

    Parameters
    ----------
    data : mapping
        The scene's parsed tables at one grid point (:func:`apply_point`).
    key : str
        A varied key, ``table.key``.

    Returns
    -------
    (problem, fix) or None
        The refusal's clauses: what the value does not change and why, and what to do.
    """
    scene = _table(data, "scene")
    integrator = _table(data, "integrator")
    motion = _table(data, "motion")
    default = "implicit-midpoint" if motion.get("type") == "free" else "generalized-alpha"
    given = str(integrator.get("method", default))
    method = {m.lower(): m for m in INTEGRATOR_METHODS}.get(given.lower())
    if method is None:  # not a method: the scene file's own refusal says so
        return None
    fixed = method in FIXED_STEP_METHODS  # rtol and atol steer the adaptive ones only
    same = f"so every value of {key} gives the same run here"
    if key in ("integrator.rtol", "integrator.atol") and fixed:
        return (
            f"changes nothing: the {method} method takes a fixed step and ignores rtol and "
            f"atol (the tolerances of the adaptive methods RK45, DOP853, Radau, BDF, LSODA), "
            f"{same}",
            f"drop --vary {key} (a fixed step is varied by integrator.dt), or give the "
            "scene an adaptive [integrator] method",
        )
    if key == "integrator.rho_inf" and not fixed:
        return (
            f"changes nothing: rho_inf is generalized-α's numerical damping and the {method} "
            f"method ignores it, {same}",
            f'drop --vary {key}, or give the scene [integrator] method = "generalized-alpha"',
        )
    if key == "integrator.dt" and not fixed and integrator.get("output_interval") is not None:
        return (
            f"changes nothing: the {method} method chooses its own steps and output_interval "
            f"sets the output spacing, so dt is neither and every value of {key} gives the "
            "same run here",
            f"drop --vary {key} (vary integrator.output_interval, rtol or atol), or remove "
            "[integrator] output_interval (dt is then the output spacing)",
        )
    if key == "scene.tolerance":
        if scene.get("fidelity", "manual") == "auto":
            return (
                'would need another model: with fidelity = "auto" the model is chosen and '
                "built for the tolerance, and a sweep never rebuilds it",
                "build a model per tolerance (`flexbody run` of the scene with each "
                "tolerance) and sweep each one",
            )
        return (
            'changes no run: with fidelity = "manual" the tolerance builds no model and sets '
            "no step; only the thresholds of the truncation, stiffening_limit and "
            "stress_quasi_static verdicts move",
            "drop --vary scene.tolerance; one run's results.h5 /verdicts hold the numbers to "
            "compare with any tolerance (truncation errors, prestress_growth, residual_share)",
        )
    if key == "scene.motion_stiffness" and scene.get("compare") is True:
        return (
            "changes nothing: with compare = true both theories run at every point and the "
            "sweep has a row for each; motion_stiffness only chooses which comes first",
            "drop --vary scene.motion_stiffness (or set [scene] compare = false)",
        )
    return None


def _refuse_ineffective(data: Mapping, point: Mapping[str, object]) -> None:
    """Refuse a point whose varied key changes nothing (:func:`ineffective_reason`)."""
    for key, value in point.items():
        reason = ineffective_reason(data, key)
        if reason is not None:
            problem, fix = reason
            raise SceneError(f"{key} = {_show(value)} {problem}; fix: {fix}")
