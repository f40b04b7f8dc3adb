"""Scenes bound to a model: the scene file's content plus the (truncated) model.

:func:`bind_scene` takes a validated :class:`~flexbody.dynamics.scene_file.SceneFile`
(no model needed to read one) and a model — read from ``[scene] model`` unless
given — and returns a frozen :class:`Scene` that holds everything a run needs:
the model truncated to ``n_modes``, the output points snapped to model nodes
(refused when farther from the body than :data:`POINT_TOLERANCE` of its size)
and the time step: a given one checked against the resolution limit of the method
(:func:`flexbody.dynamics.step_limit.time_step_limit`; ``force=True`` accepts it with a
note), none chosen by the one time-step rule
(:func:`flexbody.dynamics.step_limit.choose_time_step`, with the scene's tolerance
where ``fidelity = "auto"``), and either kept with its reason
(:attr:`Scene.time_step`).  :func:`load_scene` does both steps for a path.

Every problem raises :class:`~flexbody.core.errors.SceneError` naming the scene file,
the key and the fix.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexbody.core.errors import ModelFileError, SceneError
from flexbody.core.model import FlexibleBodyModel, read_model

from .scene_file import (
    INTEGRATOR_METHODS,
    MOTION_TYPES,
    TABLE_COLUMNS,
    THEORY_CONVENTIONAL,
    THEORY_PRESENT,
    IntegratorSettings,
    PointRequest,
    SceneFile,
    load_scene_file,
    load_scene_motion,
    load_scene_point_positions,
    override_integrator,
)
from .step_limit import (
    MIN_STEPS_PER_PERIOD,
    TimeStepChoice,
    choose_time_step,
    memory_limit,
    period_error,
    run_memory_bytes,
    run_samples,
    time_step_limit,
)

__all__ = [
    "POINT_TOLERANCE",
    "load_scene_motion",
    "THEORY_PRESENT",
    "THEORY_CONVENTIONAL",
    "INTEGRATOR_METHODS",
    "MOTION_TYPES",
    "TABLE_COLUMNS",
    "IntegratorSettings",
    "OutputPoint",
    "PointRequest",
    "Scene",
    "SceneFile",
    "TimeStepChoice",
    "bind_scene",
    "check_run_size",
    "load_scene",
    "load_scene_file",
    "load_scene_point_positions",
    "nearest_node",
    "override_integrator",
]

#: An output point farther from its nearest node than this fraction of the body's
#: size (the diagonal of the nodes' bounding box) is refused: it is not on the body.
#: 0.2 admits a point half an element off a coarse mesh (the 3-node test beams
#: snap points 0.11 of their length away) and refuses a wrong unit or a typo
#: (a point in mm for a body in m is ~1000 sizes away).
POINT_TOLERANCE = 0.2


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
    """A validated scene bound to its model: model, prescribed motion, integrator, outputs.

    The scene file's settings (``path``, ``name``, ``model_path``, ``duration``,
    ``motion_stiffness``, ``compare``, ``damping_ratio``, ``motion_type``, ``motion``,
    ``motion_file``, ``integrator``, ``source``, ``spec_path``, ``fidelity``,
    ``tolerance``, ``second_order``) are read through from :attr:`file`; what binding
    adds is held here.

    Attributes
    ----------
    file : SceneFile
        The validated scene file this scene was bound from.
    model : FlexibleBodyModel
        The model truncated to :attr:`n_modes` modes.
    n_modes_available : int
        Number of modes in the model file.
    points : tuple of OutputPoint
        The requested points snapped to model nodes.
    time_step : TimeStepChoice
        The scene's time step [time] and its reason: the given ``dt`` (``--dt`` or
        ``[integrator] dt``), else the one the rule chooses for the scene's model,
        motion, duration and method — with the scene's ``tolerance`` where
        ``fidelity = "auto"``, the engine's default otherwise.  For an adaptive
        method: the spacing of its output.
    time_step_note : str
        Why an explicit ``dt`` above the resolution limit was accepted (``--force``).
    free : FreeBinding or None
        A free scene's binding (:func:`flexbody.dynamics.free_scene.bind_free`: the
        model with its hub, the held speeds, the rigid-motion estimate the time step
        was chosen for); None for a prescribed motion.
    bodies : BodyLayout or None
        A ``[[bodies]]`` scene's layout (:func:`flexbody.dynamics.bodies.unite_models`):
        :attr:`model` is then the union of the placed bodies, each truncated to its own
        ``n_modes``, and ``n_modes_available`` the sum of the bodies' model modes.
    point_axes : (n_points, 3, 3) ndarray or None
        With bodies: each output point's body axes R (columns in B); the results
        report its displacement ``Rᵀ u`` in the body's own frame.
    """

    file: SceneFile
    model: FlexibleBodyModel
    n_modes_available: int
    points: tuple[OutputPoint, ...]
    time_step: TimeStepChoice
    time_step_note: str = ""
    free: object | None = None
    bodies: object | None = None
    point_axes: np.ndarray | None = None

    def __getattr__(self, name: str):
        """The scene file's settings, read through (only names not held here)."""
        if name.startswith("__"):
            raise AttributeError(name)
        try:
            file = object.__getattribute__(self, "file")
        except AttributeError:
            raise AttributeError(name) from None
        return getattr(file, name)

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


def _scene_error(scene: SceneFile, where: str, problem: str, fix: str) -> SceneError:
    return SceneError(f"scene file {scene.path}: {where}: {problem}; fix: {fix}")


def _read_bound_model(scene: SceneFile) -> FlexibleBodyModel:
    path = scene.model_path
    if not path.is_file():
        spec = scene.spec_path if scene.spec_path is not None else "SPEC.toml"
        relative = path.is_relative_to(scene.path.parent.resolve().parent)
        raise _scene_error(
            scene,
            "[scene] model",
            f"model file {path} does not exist"
            + (
                f" (path is relative to the scene file's folder {scene.path.parent})"
                if relative
                else ""
            ),
            f"build it with `flexbody build {spec} -o {path}` (or run the scene through "
            f"`flexbody run {scene.path}`, which builds it from [scene] spec), or correct the "
            "path",
        )
    try:
        return read_model(path)
    except ModelFileError as exc:
        raise ModelFileError(f"scene file {scene.path}: [scene] model: {exc}") from exc


def _truncate(scene: SceneFile, model: FlexibleBodyModel) -> FlexibleBodyModel:
    if scene.n_modes is None:
        return model
    if not 1 <= scene.n_modes <= model.n_modes:
        raise _scene_error(
            scene,
            "[scene] n_modes",
            f"{scene.n_modes} is out of range: the model has {model.n_modes} modes",
            f"choose 1..{model.n_modes} or remove the key to keep all modes",
        )
    try:
        return model.truncated(scene.n_modes)
    except ModelFileError as exc:
        raise _scene_error(
            scene, "[scene] n_modes", str(exc), "change n_modes as suggested"
        ) from exc


def _bounding_box_diagonal(nodes: np.ndarray) -> float:
    """Diagonal of the bounding box of ``nodes`` (n, 3) [length].

    The point-snapping scale only: :func:`flexbody.dynamics.validity.body_size` (distance
    from the clamp) is the body size L of the validity checks.
    """
    nodes = np.asarray(nodes, dtype=float).reshape(-1, 3)
    if nodes.shape[0] == 0:
        return 0.0
    return float(np.linalg.norm(nodes.max(axis=0) - nodes.min(axis=0)))


def _snap_points(scene: SceneFile, model: FlexibleBodyModel) -> tuple[OutputPoint, ...]:
    size = _bounding_box_diagonal(model.nodes)
    units = model.units.length
    points = []
    for i, request in enumerate(scene.points, start=1):
        index, distance = nearest_node(model.nodes, request.position)
        if size > 0 and distance > POINT_TOLERANCE * size:
            node = model.nodes[index]
            raise _scene_error(
                scene,
                f"[[output.points]] #{i} position",
                f"point {request.name!r} at {np.round(request.position, 6).tolist()} {units} is "
                f"{distance:.4g} {units} from the nearest node of the body "
                f"({np.round(node, 6).tolist()}), more than {POINT_TOLERANCE:g} × the body's size "
                f"{size:.4g} {units} (bounding-box diagonal); it is not on the body",
                f"give a position on the body, in the model's unit of length ({units})",
            )
        points.append(
            OutputPoint(
                name=request.name,
                requested_position=request.position,
                node_index=index,
                node_position=model.nodes[index].copy(),
                distance=distance,
            )
        )
    return tuple(points)


def _check_time_step(scene: SceneFile, model: FlexibleBodyModel, force: bool, motion) -> str:
    dt = scene.integrator.dt
    if dt is None:
        return ""
    settings = scene.integrator
    limit, why = time_step_limit(model, motion, scene.duration, settings.method, settings.rho_inf)
    if limit is None or dt <= limit:
        return ""
    steps = MIN_STEPS_PER_PERIOD * limit / dt
    error = period_error(2 * math.pi / steps, settings.rho_inf)
    problem = (
        f"dt = {dt:g} is above the resolution limit {limit:.4g} of {why}; dt = {dt:g} is "
        f"{steps:.3g} steps per that period (period error {error:.1%})"
    )
    if force:
        return f"time step forced: {problem}"
    raise _scene_error(
        scene,
        "--dt" if "dt" in scene.overrides else "[integrator] dt",
        problem,
        f"use dt ≤ {limit:.4g} (or give no dt: the engine then chooses one), "
        "or pass --force to run anyway",
    )


def _time_step(scene: SceneFile, model: FlexibleBodyModel, note: str, motion) -> TimeStepChoice:
    settings = scene.integrator
    if settings.dt is not None:
        where = "--dt" if "dt" in scene.overrides else "[integrator] dt"
        reason = f"given ({where} = {settings.dt:g})" + (f"; {note}" if note else "")
        return TimeStepChoice(dt=settings.dt, reason=reason)
    tolerance = scene.tolerance if scene.fidelity == "auto" else None
    return choose_time_step(
        model,
        motion,
        scene.duration,
        method=settings.method,
        tolerance=tolerance,
        rho_inf=settings.rho_inf,
        output_interval=settings.output_interval,
    )


def _body_error(scene: SceneFile, body, key: str, problem: str, fix: str) -> SceneError:
    return _scene_error(scene, f"{body.where} {key}", problem, fix)


def _read_body_model(scene: SceneFile, body) -> FlexibleBodyModel:
    path = body.model_path
    if not path.is_file():
        spec = body.spec_path if body.spec_path is not None else "SPEC.toml"
        raise _body_error(
            scene,
            body,
            "model",
            f"model file {path} does not exist (path is relative to the scene file's folder "
            f"{scene.path.parent})",
            f"build it with `flexbody build {spec} -o {path}` (or run the scene through "
            f"`flexbody run {scene.path}`, which builds it from the body's spec), or correct "
            "the path",
        )
    try:
        return read_model(path)
    except ModelFileError as exc:
        raise ModelFileError(f"scene file {scene.path}: {body.where} model: {exc}") from exc


def _truncate_body(scene: SceneFile, body, model: FlexibleBodyModel) -> FlexibleBodyModel:
    if body.n_modes is None:
        return model
    if body.n_modes > model.n_modes:
        raise _body_error(
            scene,
            body,
            "n_modes",
            f"{body.n_modes} is out of range: the model {body.model_path} has {model.n_modes} "
            "modes",
            f"choose 1..{model.n_modes} or remove the key to keep all modes",
        )
    try:
        return model.truncated(body.n_modes)
    except ModelFileError as exc:
        raise _body_error(scene, body, "n_modes", str(exc), "change n_modes as suggested") from exc


def _snap_body_points(scene: SceneFile, body, model: FlexibleBodyModel, offset: int):
    """A body's points snapped on its own model (its frame), as OutputPoints in B."""
    size = _bounding_box_diagonal(model.nodes)
    units = model.units.length
    points = []
    for i, request in enumerate(body.points, start=1):
        index, distance = nearest_node(model.nodes, request.position)
        if size > 0 and distance > POINT_TOLERANCE * size:
            raise _scene_error(
                scene,
                f"[[bodies.output.points]] #{i} of {body.where} position",
                f"point {request.name!r} at {np.round(request.position, 6).tolist()} {units} "
                f"(the body's own frame) is {distance:.4g} {units} from the nearest node of "
                f"the body, more than {POINT_TOLERANCE:g} × its size {size:.4g} {units}; it "
                "is not on the body",
                "give a position on the body in the body's own frame (its model's "
                f"coordinates, {units})",
            )
        to_b = body.position + body.axes @ np.asarray(request.position, dtype=float)
        points.append(
            OutputPoint(
                name=request.name,
                requested_position=to_b,
                node_index=offset + index,
                node_position=body.position + body.axes @ model.nodes[index],
                distance=distance,
            )
        )
    return points


def _bind_bodies(scene: SceneFile, models: Mapping[str, FlexibleBodyModel] | None):
    """The union of the scene's placed bodies, its layout, points and point axes."""
    from .bodies import overlapping_bodies, place_model, unite_models

    kept, placed, points, axes = [], [], [], []
    available = 0
    offset = 0
    for body in scene.bodies:
        full = (
            models[body.name]
            if models is not None and body.name in models
            else _read_body_model(scene, body)
        )
        available += full.n_modes
        model = _truncate_body(scene, body, full)
        kept.append(model)
        placed.append(place_model(model, body.position, body.axes))
        body_points = _snap_body_points(scene, body, model, offset)
        points += body_points
        axes += [body.axes] * len(body_points)
        offset += model.n_nodes
    systems = {m.units.system for m in kept}
    if len(systems) > 1:
        raise _scene_error(
            scene,
            "[[bodies]] model",
            f"the bodies' models are in different unit systems {sorted(systems)}",
            "build every body's model in one unit system",
        )
    names = [b.name for b in scene.bodies]
    positions = np.array([b.position for b in scene.bodies])
    for a, b, gap in overlapping_bodies(names, placed, positions):
        warnings.warn(
            f"scene file {scene.path}: [[bodies]]: bodies {a!r} and {b!r} overlap in space "
            f"(nodes {gap:.3g} {kept[0].units.length} apart away from their clamps); each is "
            "simulated as if the other were not there: check their position and axes",
            stacklevel=3,
        )
    union, layout = unite_models(names, placed, positions, np.array([b.axes for b in scene.bodies]))
    point_axes = np.array(axes).reshape(-1, 3, 3)
    return union, layout, tuple(points), point_axes, available


def bind_scene(
    scene: SceneFile,
    model: FlexibleBodyModel | None = None,
    *,
    force: bool = False,
    body_models: Mapping[str, FlexibleBodyModel] | None = None,
) -> Scene:
    """A scene file bound to its model: truncated, points snapped, time step checked or chosen.

    Parameters
    ----------
    scene : SceneFile
        From :func:`~flexbody.dynamics.scene_file.load_scene_file` (and
        :func:`~flexbody.dynamics.scene_file.override_integrator`).
    model : FlexibleBodyModel, optional
        The full model; default: read ``scene.model_path``.
    force : bool
        Accept an explicit ``dt`` above :func:`~flexbody.dynamics.step_limit.time_step_limit`
        (the note is kept in :attr:`Scene.time_step_note`).
    body_models : mapping of str to FlexibleBodyModel, optional
        With ``[[bodies]]``: models by body name (the others are read from their files).

    A ``[[bodies]]`` scene binds the union of its placed bodies
    (:mod:`flexbody.dynamics.bodies`): each body's model truncated to its ``n_modes``,
    placed at its frame, its points snapped on its own nodes; the union is the model
    the run sees (:attr:`Scene.bodies` keeps the layout).

    A free scene (``[motion] type = "free"``) is bound by
    :func:`flexbody.dynamics.free_scene.bind_free` too (:attr:`Scene.free`); its time
    step is chosen, or checked, for the rigid-body estimate of B's motion.

    Raises
    ------
    SceneError
        Missing model file, ``n_modes`` out of range or splitting a
        repeated-frequency cluster, an output point off the body, a ``dt`` that
        does not resolve the fastest kept mode or the motion.
    ModelFileError
        If the model file exists but cannot be read as a flexbody model.
    """
    layout, point_axes = None, None
    if scene.has_bodies:
        truncated, layout, points, point_axes, available = _bind_bodies(scene, body_models)
    else:
        full_model = model if model is not None else _read_bound_model(scene)
        truncated = _truncate(scene, full_model)
        points = _snap_points(scene, truncated)
        available = full_model.n_modes
    free = None
    motion = scene.motion
    if scene.is_free:  # the step rule sees the rigid-body estimate of B's motion
        from .free_scene import bind_free

        free = bind_free(scene.motion, truncated, scene.duration)
        motion = free.estimate
    note = _check_time_step(scene, truncated, force, motion)
    return Scene(
        file=scene,
        model=truncated,
        n_modes_available=available,
        points=points,
        time_step=_time_step(scene, truncated, note, motion),
        time_step_note=note,
        free=free,
        bodies=layout,
        point_axes=point_axes,
    )


def _table_step_words(scene: Scene) -> str:
    """For a motion table whose shortest row interval is far below the chosen step's
    scale: where it is (it makes the spline swing and the step rule follow it)."""
    from .motion import TabulatedMotion

    motion = scene.motion if not scene.is_free else scene.motion.prescribed
    if not isinstance(motion, TabulatedMotion) or motion.time.size < 2:
        return ""
    gaps = np.diff(motion.time)
    k = int(np.argmin(gaps))
    where = f"motion table {scene.motion_file}" if scene.motion_file else "the motion table"
    return (
        f"; {where} has rows only {gaps[k]:.3g} {scene.model.units.time} apart (t = "
        f"{motion.time[k]:.10g} and {motion.time[k + 1]:.10g}): a jump there makes its "
        f"{motion.interpolation} swing and the step rule follow it — spread the change over "
        "several rows"
        + (', or write interpolation = "pchip" in [motion]' if not scene.is_free else "")
    )


def check_run_size(scene: Scene) -> None:
    """Refuse a run whose steps and stored outputs would not fit in memory.

    The estimate is :func:`~flexbody.dynamics.step_limit.run_memory_bytes` for the
    scene's steps, stored samples (``output_interval``), modes, output points and
    theories; the limit :func:`~flexbody.dynamics.step_limit.memory_limit` (the sweep's:
    half the memory available now).  Called before anything is integrated.

    Raises
    ------
    SceneError
        With the steps, the memory, the limit, what set the step and the fixes.
    """
    settings = scene.integrator
    dt = scene.time_step.dt
    n_steps, n_samples = run_samples(scene.duration, dt, settings.output_interval, settings.method)
    need = run_memory_bytes(
        n_steps,
        n_samples,
        scene.n_modes,
        n_points=len(scene.points),
        n_theories=len(scene.theories),
        free=scene.is_free,
    )
    limit, available, fraction = memory_limit()
    if need <= limit:
        return
    given = settings.dt is not None
    where = ("--dt" if "dt" in scene.overrides else "[integrator] dt") if given else "dt"
    steps = f"{n_steps:,} steps of dt = {dt:.4g}" if n_steps else f"output spacing {dt:.4g}"
    problem = (
        f"the run is {steps} over duration {scene.duration:g} {scene.model.units.time} ("
        + (f"{where} as given" if given else f"dt from the step rule: {scene.time_step.reason}")
        + f"), {n_samples:,} stored samples × {len(scene.theories)} theories; its arrays need "
        f"about {need / 2**30:.3g} GB, more than {fraction:.0%} of the "
        f"{available / 2**30:.3g} GB available"
    )
    motion = scene.free.estimate if scene.is_free else scene.motion
    resolution, _ = time_step_limit(
        scene.model, motion, scene.duration, settings.method, settings.rho_inf
    )
    upto = f" (up to the resolution limit {resolution:.4g})" if resolution else ""
    fix = (
        f"a larger {'dt' if given else '[integrator] dt'}{upto}, a larger [integrator] "
        "output_interval (fewer stored samples), or a shorter [scene] duration"
    )
    raise _scene_error(
        scene,
        where if given else "[integrator]",
        problem,
        fix + ("" if given else _table_step_words(scene)),
    )


def load_scene(path: str | Path, *, dt: float | None = None, force: bool = False) -> Scene:
    """Read, validate and bind a scene file to its model.

    Parameters
    ----------
    path : str or Path
        The TOML scene file; relative paths inside it are relative to its folder.
    dt : float, optional
        Override of ``[integrator] dt`` (validated like the key).
    force : bool
        See :func:`bind_scene`.

    Returns
    -------
    Scene
        With the model read and truncated to ``n_modes``, the motion built and
        the output points snapped to their nearest nodes.

    Raises
    ------
    SceneError, ModelFileError
        As :func:`~flexbody.dynamics.scene_file.load_scene_file` and :func:`bind_scene`.
    """
    return bind_scene(override_integrator(load_scene_file(path), dt=dt), force=force)
