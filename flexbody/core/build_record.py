"""How a model was built: the typed ``/build`` record of a schema-2 model file.

A model file answers two questions besides its matrices: *is it still the model of its
inputs?* and *what did the build decide?*  Both are answered by content, never by file
times, so a model copied with ``cp -p`` or ``rsync -a`` is not rebuilt for nothing and a
spec edited and saved back unchanged does not trigger a build.

- **Inputs**, by SHA-256 of their bytes (not by path: a project folder moved or copied
  elsewhere keeps its models): the spec, every geometry or deck file the build read
  (:attr:`BuildRecord.input_files`), the scene a ``fidelity = "auto"`` choice was made
  for (:attr:`BuildRecord.scene_hash`, with its motion table), the output-point positions
  that got second-order matrices, and flexbody's ``major.minor`` version (a new minor
  version may change what a build computes; a patch release may not).
- **Decisions**: the fidelity (``"manual"`` or ``"auto"``) with auto's reasons, the time
  step chosen for the scene and why, the static-correction load sets, and the energy-norm
  truncation error of every load set's static response on the vibration modes
  (:mod:`flexbody.preprocess.truncation`), read back by the validity verdicts.
- **Versions** of flexbody and of the libraries that computed it.

The HDF5 layout is written and read by :mod:`flexbody.core.model` (the one schema
module; docs/model-format.md).  A schema-1 file has no ``/build``: it reads as a record
with ``recorded = False`` whose decisions come from the old metadata keys, and staleness
of such a model falls back to file times (with a note).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "BuildRecord",
    "InputFile",
    "current_versions",
    "file_digest",
    "flexbody_version",
    "input_file",
    "major_minor",
    "scene_digest",
    "stale_reasons",
]

#: Libraries whose versions a build records when they are loaded (never imported here).
_RECORDED_LIBRARIES = (
    "numpy",
    "scipy",
    "h5py",
    "gmsh",
    "dolfinx",
    "petsc4py",
    "slepc4py",
    "numba",
    "pyNastran",
)
_CHUNK = 1 << 20


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes, as 64 hex digits."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(_CHUNK), b""):
            digest.update(chunk)
    return digest.hexdigest()


def scene_digest(scene_path: str | os.PathLike, motion_file: str | os.PathLike | None) -> str:
    """SHA-256 over a scene file's bytes and its motion table's (when it has one): what a
    ``fidelity = "auto"`` choice depends on."""
    digest = hashlib.sha256(file_digest(scene_path).encode())
    if motion_file is not None and Path(motion_file).is_file():
        digest.update(file_digest(motion_file).encode())
    return digest.hexdigest()


def flexbody_version() -> str:
    """The installed flexbody version (``"unknown"`` when it is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("flexbody")
    except PackageNotFoundError:
        return "unknown"


def major_minor(version: str) -> str:
    """``"0.1"`` of ``"0.1.3"`` (the part of a version that may change what a build gives)."""
    return ".".join(str(version).split(".")[:2])


def current_versions() -> dict[str, str]:
    """flexbody's version and those of the numerical libraries loaded in this process."""
    out = {"flexbody": flexbody_version()}
    for name in _RECORDED_LIBRARIES:
        module = sys.modules.get(name)
        value = getattr(module, "__version__", None) if module is not None else None
        if value is not None:
            out[name] = str(value)
    return out


@dataclass(frozen=True)
class InputFile:
    """One file a build read: its path when it was read (for messages) and its SHA-256."""

    path: str
    sha256: str


def input_file(path: str | os.PathLike) -> InputFile:
    """The :class:`InputFile` of an existing file (resolved path, digest of its bytes)."""
    path = Path(path).resolve()
    return InputFile(str(path), file_digest(path))


@dataclass(frozen=True)
class BuildRecord:
    """What a model was built from and what the build decided (``/build``, schema 2).

    Attributes
    ----------
    spec_path : str
        The spec file (resolved; ``""`` for a build from arrays or matrices).
    spec_hash : str
        SHA-256 of the spec file's bytes (``""`` without a spec file).
    input_files : tuple of InputFile
        Every geometry, CAD, mesh or deck file the build read, with its SHA-256.
    output_points : (p, 3) array
        Positions in B whose nearest nodes got second-order matrices [length].
    fidelity : str
        ``"manual"`` (the spec as written) or ``"auto"`` (chosen for a scene's tolerance).
    fidelity_reasons : tuple of str
        Auto's reasons, one per decision, in the order it printed them.
    scene_hash : str
        Auto only: SHA-256 of the scene file and its motion table (the choice depends on
        both); ``""`` otherwise.
    time_step : float
        The time step chosen for the scene [time]; NaN when the build chose none.
    time_step_reason : str
        Why that step, in words.
    static_correction_sets : tuple of str
        Names (:data:`flexbody.core.model.LOAD_SET_NAMES`) of the load sets whose static
        responses were added to the basis.
    truncation_errors : mapping of str to float
        Energy-norm truncation error of each solved load set's static response on the
        vibration modes (fraction; 0 for a set whose static response is zero, the sets
        not solved are absent).
    versions : mapping of str to str
        flexbody's version and the numerical libraries' (``current_versions``).
    recorded : bool
        False for a schema-1 file, whose record is rebuilt from its old metadata keys and
        has no input hashes.
    """

    spec_path: str = ""
    spec_hash: str = ""
    input_files: tuple[InputFile, ...] = ()
    output_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    fidelity: str = "manual"
    fidelity_reasons: tuple[str, ...] = ()
    scene_hash: str = ""
    time_step: float = math.nan
    time_step_reason: str = ""
    static_correction_sets: tuple[str, ...] = ()
    truncation_errors: Mapping[str, float] = field(default_factory=dict)
    versions: Mapping[str, str] = field(default_factory=dict)
    recorded: bool = True

    def __post_init__(self) -> None:
        if self.fidelity not in ("manual", "auto"):
            raise ValueError(f"fidelity must be 'manual' or 'auto', got {self.fidelity!r}")
        points = np.asarray(self.output_points, dtype=float).reshape(-1, 3)
        object.__setattr__(self, "output_points", points)
        object.__setattr__(self, "input_files", tuple(self.input_files))
        object.__setattr__(self, "fidelity_reasons", tuple(map(str, self.fidelity_reasons)))
        object.__setattr__(
            self, "static_correction_sets", tuple(map(str, self.static_correction_sets))
        )
        errors = {str(k): float(v) for k, v in dict(self.truncation_errors).items()}
        object.__setattr__(self, "truncation_errors", errors)
        object.__setattr__(self, "versions", {str(k): str(v) for k, v in self.versions.items()})
        object.__setattr__(self, "time_step", float(self.time_step))

    @property
    def flexbody_version(self) -> str:
        """The flexbody version that built the model (``""`` when not recorded)."""
        return self.versions.get("flexbody", "")

    def replace(self, **changes) -> BuildRecord:
        """A copy with ``changes`` (the record is frozen)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def for_inputs(
        cls,
        spec_path: str | os.PathLike | None,
        inputs: Sequence[str | os.PathLike | None] = (),
    ) -> BuildRecord:
        """The provenance part of a record: spec and input-file digests, versions now."""
        spec = Path(spec_path).resolve() if spec_path is not None else None
        files = []
        for path in inputs:
            if path is not None and Path(path).is_file():
                entry = input_file(path)
                if entry not in files:
                    files.append(entry)
        return cls(
            spec_path="" if spec is None else str(spec),
            spec_hash="" if spec is None else file_digest(spec),
            input_files=tuple(files),
            versions=current_versions(),
        )


def stale_reasons(
    record: BuildRecord,
    spec_path: str | os.PathLike | None,
    inputs: Sequence[str | os.PathLike | None] = (),
    *,
    scene_hash: str | None = None,
) -> list[str]:
    """Why a model with ``record`` is not the model of these inputs (empty: up to date).

    Parameters
    ----------
    record : BuildRecord
        The model's record (``recorded`` must be True: schema-1 records carry no digests).
    spec_path : path, optional
        The spec the model should be built from.
    inputs : sequence of paths
        The geometry/deck files that spec reads now.
    scene_hash : str, optional
        For ``fidelity = "auto"``: the digest of the scene and its motion table now.

    Returns
    -------
    list of str
        One phrase per difference, e.g. ``"meshes/beam.toml changed"``.
    """
    reasons = []
    if spec_path is not None and record.spec_hash != file_digest(spec_path):
        reasons.append(
            f"{spec_path} changed" if record.spec_hash else "it was not built from a spec file"
        )
    recorded = {f.sha256: f.path for f in record.input_files}
    current = set()
    for path in inputs:
        if path is None or not Path(path).is_file():
            continue  # the build itself reports a missing geometry
        digest = file_digest(path)
        current.add(digest)
        if digest not in recorded:
            reasons.append(f"{path} changed")
    if len(reasons) == 0:
        gone = [p for digest, p in recorded.items() if digest not in current]
        if gone:
            reasons.append(f"it was built from a file the spec no longer reads ({gone[0]})")
    if scene_hash is not None and record.scene_hash != scene_hash:
        reasons.append(
            "the scene its automatic fidelity was chosen for changed"
            if record.fidelity == "auto"
            else 'it was built by hand, not by fidelity = "auto" for this scene'
        )
    built, now = major_minor(record.flexbody_version), major_minor(flexbody_version())
    if built != now and "unknown" not in (record.flexbody_version, flexbody_version()):
        reasons.append(f"it was built by flexbody {record.flexbody_version or '?'}, this is {now}")
    return reasons
