"""Campbell diagram: modal frequencies about a steady spin.

About a steady spin ``ω = Ω n`` (O fixed, α = 0) the modal equations are
``q̈ + G q̇ + K q = r`` with constant ``G = 2 ω·g`` (gyroscopic) and
``K = Λ + D:E + Σ_k A_k S⁽ᵏ⁾`` (``D = Ω²(n nᵀ − U)``, ``A4..12`` its
columns; the motion-stiffness sum is dropped for the conventional theory).
The frequencies are the imaginary parts of the eigenvalues of the state
matrix ``[[0, I], [−K, −G]]`` (they come in pairs ±iω).  A mode that has lost
stability by divergence (a real pair ±σ) is reported with frequency 0.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from . import equations as eqs
from .errors import SceneError
from .model import FlexibleBodyModel
from .motion import FrameState

__all__ = ["campbell_frequencies", "write_campbell"]


def _axis(spin_axis) -> np.ndarray:
    a = np.asarray(spin_axis, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        raise SceneError(f"spin_axis must be 3 finite numbers, not all zero; got {spin_axis!r}")
    return a / np.linalg.norm(a)


def campbell_frequencies(
    model: FlexibleBodyModel, spin_axis, speeds, *, motion_stiffness: bool = True
) -> np.ndarray:
    """Natural frequencies of the modal equations linearized about steady spin.

    Parameters
    ----------
    model : FlexibleBodyModel
    spin_axis : (3,)
        Spin axis in B (normalized internally); O is fixed.
    speeds : (n_speeds,) array
        Spin rates Ω [rad/time].
    motion_stiffness : bool
        Present theory (True) or conventional theory (False).

    Returns
    -------
    (n_speeds, ν) array
        Frequencies [rad/time], ascending per row; 0 for a divergent mode.
    """
    axis = _axis(spin_axis)
    omegas = np.atleast_1d(np.asarray(speeds, dtype=float))
    if omegas.ndim != 1 or not np.all(np.isfinite(omegas)):
        raise SceneError("speeds must be a 1-D array of finite spin rates")
    terms = eqs.body_terms(model, motion_stiffness=motion_stiffness)
    nu = model.n_modes
    zero = np.zeros(3)
    out = np.empty((omegas.shape[0], nu))
    for row, spin in enumerate(omegas):
        state = FrameState(zero, zero, spin * axis, zero)
        g, k, _ = eqs.prescribed_modal_system(terms, state)
        a = np.block([[np.zeros((nu, nu)), np.eye(nu)], [-k, -g]])
        lam = np.linalg.eigvals(a)
        out[row] = np.sort(np.abs(lam.imag))[::2]
    return out


def write_campbell(
    model: FlexibleBodyModel,
    spin_axis,
    max_speed: float,
    outdir: str | os.PathLike,
    n_speeds: int = 41,
) -> Path:
    """Write ``campbell.csv`` and ``campbell.png`` for both theories.

    Parameters
    ----------
    model : FlexibleBodyModel
    spin_axis : (3,)
    max_speed : float
        Largest spin rate [rad/time], > 0; speeds are ``linspace(0, max, n)``.
    outdir : path
        Output folder (created).
    n_speeds : int
        Number of spin rates (≥ 2).

    Returns
    -------
    Path
        The CSV: columns ``spin,theory,f1..fN`` (rad/time; ``theory`` is
        ``present`` or ``conventional``; frequencies ascending).
    """
    if not (np.isfinite(max_speed) and max_speed > 0):
        raise SceneError(f"max_speed must be positive and finite, got {max_speed!r}")
    if int(n_speeds) < 2:
        raise SceneError(f"n_speeds must be at least 2, got {n_speeds!r}")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    speeds = np.linspace(0.0, float(max_speed), int(n_speeds))
    curves = {
        "present": campbell_frequencies(model, spin_axis, speeds, motion_stiffness=True),
        "conventional": campbell_frequencies(model, spin_axis, speeds, motion_stiffness=False),
    }
    path = out / "campbell.csv"
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["spin", "theory", *[f"f{i + 1}" for i in range(model.n_modes)]])
        for theory, freq in curves.items():
            for spin, row in zip(speeds, freq, strict=True):
                writer.writerow([f"{spin:.10g}", theory, *[f"{f:.10g}" for f in row]])
    _plot(speeds, curves, out / "campbell.png", model.units.time)
    return path


def _plot(speeds, curves, path: Path, time_unit: str) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    styles = {"present": ("-", "k"), "conventional": ("--", "tab:red")}
    for theory, freq in curves.items():
        ls, color = styles[theory]
        for i in range(freq.shape[1]):
            ax.plot(speeds, freq[:, i], ls, color=color, label=theory if i == 0 else None)
    ax.plot(speeds, speeds, ":", color="gray", label="1× spin")
    ax.set_xlabel(f"spin Ω [rad/{time_unit}]")
    ax.set_ylabel(f"frequency [rad/{time_unit}]")
    ax.set_title("Campbell diagram")
    ax.legend(loc="upper left")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
