"""Campbell diagram: modal frequencies about a steady spin, modes tracked by identity.

About a steady spin ``ω = Ω n`` (O fixed, α = 0) the modal equations are
``q̈ + G q̇ + K q = r`` with constant ``G = 2 ω·g`` (gyroscopic) and
``K = Λ + D:E + Σ_k A_k S⁽ᵏ⁾`` (``D = Ω²(n nᵀ − U)``, ``A4..12`` its
columns; the motion-stiffness sum is dropped for the conventional theory).
The eigenvalues of the state matrix ``[[0, I], [−K, −G]]`` come in pairs
``λ, −λ̄``; each physical mode is one representative ``λ = σ + iω`` (ω ≥ 0,
and σ ≥ 0 for a real pair).  ``ω`` is its frequency and ``σ`` its growth rate:
a mode with ``σ > 0`` is unstable — by divergence when ``ω = 0`` (its frequency
is then reported as NaN, never 0) or by flutter otherwise.

Identity across speeds (:func:`campbell_modes`): the representative
eigenvectors ``x`` (modal coordinates; mass-orthonormal, so the plain Hermitian
product is the kinetic-energy metric) at one speed are matched to those at the
previous speed by the assignment that maximizes the sum of the modal assurance
criteria ``|x_aᴴ x_b|² / (|x_a|²|x_b|²)``, so a mode keeps its number through
frequency crossings (flapwise and chordwise modes of a blade cross).

Direction: the kinetic energy of the mode's displacement split along b1, b2, b3
(``xᴴ E_aa x`` with ``E_jk = ∫ φ_j φ_kᵀ dm``) and the rest (nodal rotary
inertia: torsion of beams).  When the body's centre of mass lies off the spin
axis, the radial direction ``r̂`` (from O to the centre of mass, normal to n)
names the components: axial (along r̂), flapwise (along n), chordwise (along
n × r̂), rotation (the rest); otherwise b1, b2, b3, rotation.

Truncation warning (:func:`coriolis_truncation_bound`): spin couples the
in-plane motion of mode j to the field ``n × φ_j`` (Coriolis), which for an
in-plane bending mode is radial — axial motion.  The part of it the basis cannot
represent, ``m_j = ∫|n × φ_j|² dm − Σ_k (n·g_jk)²``, couples to modes above the
highest kept frequency ``ω_ν``; for a gyroscopic pair the frequency moves by
``−½ γ²/(ω_k² − ω_j²)`` with ``γ = 2Ω n·g_jk``, so the missing modes shift ω_j by
at most ``2 Ω² m_j / (ω_ν² − ω_j²)`` (relative).  It is a bound (the first axial
mode of a slender beam lies far above ω_ν, so the true shift is usually much
smaller); where it exceeds the tolerance the output says so and what to add.
"""

from __future__ import annotations

import csv
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexbody.core.errors import SceneError
from flexbody.core.model import FlexibleBodyModel

from . import equations as eqs
from .motion import FrameState

__all__ = [
    "CampbellModes",
    "campbell_frequencies",
    "campbell_modes",
    "coriolis_truncation_bound",
    "truncation_warnings",
    "parse_speeds",
    "write_campbell",
]

#: Relative size below which a real or imaginary part counts as zero.
_ZERO = 1e-9
#: Component names when the spin geometry defines them, and the fallback.
SPIN_COMPONENTS = ("axial", "flapwise", "chordwise", "rotation")
BODY_COMPONENTS = ("b1", "b2", "b3", "rotation")


def _axis(spin_axis) -> np.ndarray:
    a = np.asarray(spin_axis, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        raise SceneError(f"spin_axis must be 3 finite numbers, not all zero; got {spin_axis!r}")
    return a / np.linalg.norm(a)


def _speeds(speeds) -> np.ndarray:
    omegas = np.atleast_1d(np.asarray(speeds, dtype=float))
    if omegas.ndim != 1 or omegas.size == 0 or not np.all(np.isfinite(omegas)):
        raise SceneError(
            f"speeds must be a non-empty 1-D list of finite spin rates, got {speeds!r}"
        )
    return omegas


def parse_speeds(text: str) -> np.ndarray:
    """``"0,50,100"`` → array of spin rates; a clear error for anything else.

    Raises
    ------
    SceneError
        Empty items, non-numbers, NaN/Inf, negative rates.
    """
    items = [s.strip() for s in str(text).split(",")]
    values = []
    for i, item in enumerate(items, start=1):
        try:
            value = float(item)
        except ValueError:
            raise SceneError(
                f"--speeds item {i} ({item!r}) is not a number; write the spin rates as "
                "comma-separated numbers, e.g. --speeds 0,50,100"
            ) from None
        if not np.isfinite(value) or value < 0:
            raise SceneError(
                f"--speeds item {i} ({item!r}) must be a finite rate ≥ 0 [rad/time]; the sense "
                "of the spin is set by --spin-axis"
            )
        values.append(value)
    return np.array(values)


def _modal_system(terms, axis: np.ndarray, spin: float) -> tuple[np.ndarray, np.ndarray]:
    zero = np.zeros(3)
    g, k, _ = eqs.prescribed_modal_system(terms, FrameState(zero, zero, spin * axis, zero))
    return g, k


def _representatives(g: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One eigenvalue ``σ + iω`` (ω ≥ 0; σ ≥ 0 for real pairs) per mode, and its vector.

    Returns
    -------
    lam : (ν,) complex
    vectors : (ν, ν) complex
        Column j: modal-coordinate part of the eigenvector of ``lam[j]``, unit norm.
    """
    nu = k.shape[0]
    a = np.block([[np.zeros((nu, nu)), np.eye(nu)], [-k, -g]])
    lam, vec = np.linalg.eig(a)
    scale = max(np.abs(lam).max(), 1e-300)
    imag = np.where(np.abs(lam.imag) <= _ZERO * scale, 0.0, lam.imag)
    real = np.where(np.abs(lam.real) <= _ZERO * scale, 0.0, lam.real)
    order = np.lexsort((-real, -imag))[:nu]  # largest imaginary part first, then real
    x = vec[:nu, order]
    x = x / np.linalg.norm(x, axis=0, keepdims=True)
    return real[order] + 1j * imag[order], x


def _mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(ν, ν) modal assurance criteria of unit columns: ``|a_iᴴ b_j|²``."""
    return np.abs(a.conj().T @ b) ** 2


def _separate_clusters(lam: np.ndarray, x: np.ndarray, x_next: np.ndarray) -> np.ndarray:
    """Vectors of repeated eigenvalues, made definite by the next speed's.

    Within a cluster of (nearly) equal eigenvalues the solver returns arbitrary
    mixtures (docs/design.md §7); the next speed separates them.  Each member is
    replaced by the projection of its tracked successor onto the cluster's span,
    so its direction is reported for the separated mode.
    """
    out = x.copy()
    scale = max(np.abs(lam).max(), 1e-300)
    order = np.argsort(lam.imag)
    start = 0
    while start < order.size:
        stop = start + 1
        while stop < order.size and abs(lam[order[stop]] - lam[order[start]]) <= 1e-6 * scale:
            stop += 1
        members = order[start:stop]
        if members.size > 1:
            basis, _ = np.linalg.qr(x[:, members])
            projected = basis @ (basis.conj().T @ x_next[:, members])
            norms = np.linalg.norm(projected, axis=0)
            if np.all(norms > 1e-3):
                out[:, members] = projected / norms
        start = stop
    return out


def _spin_frame(model: FlexibleBodyModel, axis: np.ndarray) -> np.ndarray | None:
    """Rows axial r̂, flapwise n, chordwise n × r̂; None when r̂ is undefined."""
    c = np.asarray(model.first_moment, dtype=float)
    radial = c - (c @ axis) * axis
    size = float(np.sqrt(np.trace(model.inertia) / (2.0 * model.mass)))  # radius of gyration
    if np.linalg.norm(radial) <= 1e-6 * max(size, 1e-300) * model.mass:
        return None
    radial /= np.linalg.norm(radial)
    return np.array([radial, axis, np.cross(axis, radial)])


def _energy_fractions(model: FlexibleBodyModel, frame: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(ν, 4) kinetic-energy fractions of mode vectors x along the frame rows, and the rest."""
    e = model.modal_second_moment  # (ν, ν, 3, 3)
    out = np.empty((x.shape[1], 4))
    for row, d in enumerate(frame):
        e_d = np.einsum("jkab,a,b->jk", e, d, d)
        out[:, row] = np.real(np.einsum("jm,jk,km->m", x.conj(), e_d, x))
    out[:, 3] = 1.0 - out[:, :3].sum(axis=1)
    return np.clip(out, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class CampbellModes:
    """Modes of the spinning body at each speed, one column per tracked mode.

    Attributes
    ----------
    speeds : (n,)
        Spin rates Ω [rad/time], as given.
    theory : str
        ``"present"`` or ``"conventional"``.
    frequency : (n, ν)
        Damped natural frequency ω [rad/time]; NaN where the mode diverges.
    growth_rate : (n, ν)
        σ = Re λ [1/time]: > 0 unstable (divergence if ω is NaN, else flutter).
    stable : (n, ν) bool
        ``growth_rate`` ≤ 1e-9 × the spectrum's size.
    components : (n, ν, 4)
        Kinetic-energy fractions along :attr:`component_names`.
    component_names : tuple of 4 str
        ``axial, flapwise, chordwise, rotation`` or ``b1, b2, b3, rotation``.
    continuity : (n, ν)
        MAC of the mode with its match at the previous speed (1 at the first).
    vectors : (n, ν, ν) complex
        ``vectors[s, :, m]``: modal coordinates of tracked mode m at speed s (unit norm).
    """

    speeds: np.ndarray
    theory: str
    frequency: np.ndarray
    growth_rate: np.ndarray
    stable: np.ndarray
    components: np.ndarray
    component_names: tuple[str, ...]
    continuity: np.ndarray
    vectors: np.ndarray

    @property
    def direction(self) -> np.ndarray:
        """(n, ν) str: the dominant component of each mode at each speed."""
        names = np.array(self.component_names)
        return names[np.argmax(self.components, axis=2)]


def campbell_modes(
    model: FlexibleBodyModel, spin_axis, speeds, *, motion_stiffness: bool = True
) -> CampbellModes:
    """Track the modes of the spinning body across ``speeds`` (in the given order).

    Mode j is numbered by ascending frequency at the first speed and keeps its
    number at later speeds by eigenvector continuity (see module docstring).

    Parameters
    ----------
    model : FlexibleBodyModel
    spin_axis : (3,)
        Spin axis in B (normalized internally); O is fixed.
    speeds : (n,) array
        Spin rates Ω [rad/time].  For tracking through crossings, give them in
        order and not too far apart (each step's MAC is in ``continuity``).
    motion_stiffness : bool
        Present theory (True) or conventional theory (False).
    """
    axis = _axis(spin_axis)
    omegas = _speeds(speeds)
    terms = eqs.body_terms(model, motion_stiffness=motion_stiffness)
    frame = _spin_frame(model, axis)
    names = SPIN_COMPONENTS if frame is not None else BODY_COMPONENTS
    frame = np.eye(3) if frame is None else frame
    nu = model.n_modes
    n = omegas.size
    lam_all = np.empty((n, nu), dtype=complex)
    fractions = np.empty((n, nu, 4))
    continuity = np.ones((n, nu))
    vectors = np.empty((n, nu, nu), dtype=complex)
    previous = None
    if n > 1:  # scipy's import (0.07 s) is paid only where modes are tracked
        from scipy.optimize import linear_sum_assignment
    for row, spin in enumerate(omegas):
        lam, x = _representatives(*_modal_system(terms, axis, spin))
        if previous is None:
            order = np.argsort(lam.imag, kind="stable")  # ascending frequency at the first speed
        else:
            mac = _mac(previous, x)
            _, order = linear_sum_assignment(-mac)
            continuity[row] = mac[np.arange(nu), order]
        lam, x = lam[order], x[:, order]
        lam_all[row] = lam
        vectors[row] = x
        previous = x
    if n > 1:
        vectors[0] = _separate_clusters(lam_all[0], vectors[0], vectors[1])
        continuity[1] = np.diag(_mac(vectors[0], vectors[1]))
    for row in range(n):
        fractions[row] = _energy_fractions(model, frame, vectors[row])
    scale = max(np.abs(lam_all).max(), 1e-300)
    growth = lam_all.real
    stable = growth <= _ZERO * scale
    frequency = np.where(~stable & (lam_all.imag == 0.0), np.nan, lam_all.imag)
    return CampbellModes(
        speeds=omegas,
        theory="present" if motion_stiffness else "conventional",
        frequency=frequency,
        growth_rate=np.where(stable, 0.0, growth),
        stable=stable,
        components=fractions,
        component_names=names,
        continuity=continuity,
        vectors=vectors,
    )


def campbell_frequencies(
    model: FlexibleBodyModel, spin_axis, speeds, *, motion_stiffness: bool = True
) -> np.ndarray:
    """Natural frequencies of the modal equations linearized about steady spin, sorted.

    Parameters as :func:`campbell_modes`.

    Returns
    -------
    (n_speeds, ν) array
        Frequencies [rad/time], ascending per row, NaN (sorted last) for a
        divergent mode.  Use :func:`campbell_modes` for the modes' identity.
    """
    # The sorted frequencies do not depend on which mode is which, so the tracking of
    # campbell_modes (eigenvector continuity, energy fractions) is left out: the same
    # eigenvalues, the same zero threshold, the same NaN for a divergent mode.
    # All speeds at once: the systems of the n steady spins in one batched assembly and
    # one stacked eigenvalue call, each row's eigenvalues chosen as _representatives does.
    from .kinematics import FrameHistory

    axis = _axis(spin_axis)
    omegas = _speeds(speeds)
    terms = eqs.body_terms(model, motion_stiffness=motion_stiffness)
    n, nu = omegas.size, model.n_modes
    zero = np.zeros((n, 3))
    g, k, _ = eqs.prescribed_modal_system_batch(
        terms, FrameHistory(zero, zero, omegas[:, None] * axis, zero)
    )
    a = np.zeros((n, 2 * nu, 2 * nu))
    a[:, :nu, nu:] = np.eye(nu)
    a[:, nu:, :nu] = -k
    a[:, nu:, nu:] = -g
    lam = np.linalg.eigvals(a)
    row_scale = np.maximum(np.abs(lam).max(axis=1, keepdims=True), 1e-300)
    imag = np.where(np.abs(lam.imag) <= _ZERO * row_scale, 0.0, lam.imag)
    real = np.where(np.abs(lam.real) <= _ZERO * row_scale, 0.0, lam.real)
    order = np.lexsort((-real, -imag), axis=-1)[:, :nu]  # largest imaginary part first
    rows = np.arange(n)[:, None]
    lam_all = real[rows, order] + 1j * imag[rows, order]
    scale = max(np.abs(lam_all).max(), 1e-300) if lam_all.size else 1e-300
    stable = lam_all.real <= _ZERO * scale
    return np.sort(np.where(~stable & (lam_all.imag == 0.0), np.nan, lam_all.imag), axis=1)


def coriolis_truncation_bound(model: FlexibleBodyModel, spin_axis, result: CampbellModes):
    """Bound on the relative frequency shift from the Coriolis coupling the basis misses.

    Parameters
    ----------
    model : FlexibleBodyModel
    spin_axis : (3,)
    result : CampbellModes
        From :func:`campbell_modes` on the same model and axis.

    Returns
    -------
    (n, ν) array
        ``2 Ω² m / (ω_ν² − ω²)`` per speed and tracked mode, with ``m`` the mode's
        (energy-weighted) share of its Coriolis field ``n × φ`` outside the basis;
        inf where the mode's frequency reaches ω_ν; 0 at Ω = 0.
    """
    axis = _axis(spin_axis)
    e = model.modal_second_moment
    nu = model.n_modes
    diag = e[np.arange(nu), np.arange(nu)]  # E_jj
    field_norm = np.trace(diag, axis1=1, axis2=2) - np.einsum("jab,a,b->j", diag, axis, axis)
    coupling = model.modal_cross_moment @ axis  # (ν, ν): n·g_jk
    missing = np.clip(field_norm - np.sum(coupling**2, axis=1), 0.0, None)  # m_j per basis mode
    share = np.einsum("j,sjm->sm", missing, np.abs(result.vectors) ** 2)  # per tracked mode
    freq = np.nan_to_num(result.frequency, nan=0.0)
    gap = float(model.omega[-1]) ** 2 - freq**2
    spin2 = (result.speeds**2)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(gap > 0, 2.0 * spin2 * share / np.where(gap > 0, gap, 1.0), np.inf)
    negligible = share <= 1e-9  # no Coriolis field outside the basis (e.g. flapwise modes)
    return np.where((spin2 == 0) | negligible, 0.0, bound)


def truncation_warnings(
    model: FlexibleBodyModel, spin_axis, result: CampbellModes, tolerance: float = 0.01
) -> list[str]:
    """One message per tracked mode whose Coriolis truncation bound exceeds ``tolerance``.

    Each names the mode, the first speed where it happens, the bound and the fix.
    Modes at or above ω_ν (the top of the basis, where the bound is infinite) are
    not judged: any truncated basis has them least accurate.
    """
    bound = coriolis_truncation_bound(model, spin_axis, result)
    unit = model.units.time
    messages = []
    for mode in range(bound.shape[1]):
        over = np.flatnonzero((bound[:, mode] > tolerance) & np.isfinite(bound[:, mode]))
        if over.size == 0:
            continue
        row = int(over[0])
        size = f"{bound[row, mode]:.2%}"
        messages.append(
            f"mode {mode + 1} ({result.direction[row, mode]}): from Ω = {result.speeds[row]:.6g} "
            f"rad/{unit} the Coriolis coupling to motion the modal basis cannot represent "
            f"(axial motion, for in-plane bending) may shift its frequency by up to {size} "
            f"(bound 2Ω²m/(ω_ν² − ω²), ω_ν = {model.omega[-1]:.6g} rad/{unit}); rebuild the "
            "model with more modes, up to the first axial mode (`[modes] max_frequency_hz`), "
            "to be sure"
        )
    return messages


def write_campbell(
    model: FlexibleBodyModel,
    spin_axis,
    max_speed: float | None,
    outdir: str | os.PathLike,
    n_speeds: int = 41,
    *,
    speeds=None,
    tolerance: float = 0.01,
    all_modes: bool = False,
    peak_spin: float | None = None,
) -> Path:
    """Write ``campbell.csv`` and ``campbell.png`` for both theories.

    Parameters
    ----------
    model : FlexibleBodyModel
    spin_axis : (3,)
    max_speed : float or None
        Largest spin rate [rad/time], > 0; speeds ``linspace(0, max, n_speeds)``.
        None when ``speeds`` is given.
    outdir : path
        Output folder (created).
    n_speeds : int
        Number of spin rates (≥ 2) with ``max_speed``.
    speeds : (n,) array, optional
        The spin rates themselves (instead of ``max_speed``).
    tolerance : float
        Threshold of the Coriolis truncation warning (:func:`truncation_warnings`),
        issued as ``UserWarning``.
    all_modes : bool
        Draw every mode in ``campbell.png``; by default only those within reach of
        the spin lines and the unstable ones (:mod:`flexbody.dynamics.campbell_figure`).
    peak_spin : float, optional
        A scene's peak spin rate, drawn as a vertical line.

    Returns
    -------
    Path
        The CSV, one row per theory, speed and tracked mode, columns
        ``theory, spin, mode, frequency, growth_rate, stable, direction``, the four
        energy fractions (``axial, flapwise, chordwise, rotation`` or ``b1, b2, b3,
        rotation``) and ``continuity`` (rad/time, 1/time; ``frequency`` is NaN for a
        divergent mode, ``growth_rate`` > 0 for any unstable one).
    """
    if speeds is not None:
        grid = _speeds(speeds)
        if np.any(grid < 0):
            raise SceneError(f"speeds must be ≥ 0 (the sense is the axis'), got {grid.tolist()}")
    else:
        if max_speed is None or not (np.isfinite(max_speed) and max_speed > 0):
            raise SceneError(f"max_speed must be positive and finite, got {max_speed!r}")
        if int(n_speeds) < 2:
            raise SceneError(f"n_speeds must be at least 2, got {n_speeds!r}")
        grid = np.linspace(0.0, float(max_speed), int(n_speeds))
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    results = {
        theory: campbell_modes(model, spin_axis, grid, motion_stiffness=(theory == "present"))
        for theory in ("present", "conventional")
    }
    for message in truncation_warnings(model, spin_axis, results["present"], tolerance):
        warnings.warn(message, stacklevel=2)
    path = out / "campbell.csv"
    names = results["present"].component_names
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(
            ["theory", "spin", "mode", "frequency", "growth_rate", "stable", "direction"]
            + list(names)
            + ["continuity"]
        )
        for theory, res in results.items():
            direction = res.direction
            for row, spin in enumerate(res.speeds):
                for mode in range(model.n_modes):
                    writer.writerow(
                        [
                            theory,
                            f"{spin:.10g}",
                            mode + 1,
                            f"{res.frequency[row, mode]:.10g}",
                            f"{res.growth_rate[row, mode]:.10g}",
                            "true" if res.stable[row, mode] else "false",
                            direction[row, mode],
                            *[f"{v:.4f}" for v in res.components[row, mode]],
                            f"{res.continuity[row, mode]:.4f}",
                        ]
                    )
    _plot(
        results,
        spin_axis,
        out / "campbell.png",
        model.units.time,
        all_modes=all_modes,
        peak_spin=peak_spin,
    )
    return path


def _plot(
    results: dict[str, CampbellModes],
    spin_axis,
    path: Path,
    time_unit: str,
    *,
    all_modes: bool = False,
    peak_spin: float | None = None,
) -> None:
    # matplotlib only when plotting: validity imports this module for its numbers
    from .campbell_figure import campbell_figure

    fig, _ = campbell_figure(
        results, spin_axis, time_unit, all_modes=all_modes, peak_spin=peak_spin
    )
    fig.savefig(path, dpi=120)
