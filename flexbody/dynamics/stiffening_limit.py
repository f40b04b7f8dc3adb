"""The first-order stiffening's own limit as the spin approaches the axial frequencies
(issue 27 item 10; derivation in docs/validity.md §6).

The motion stiffness is the geometric stiffness of the inertia stresses of the
*undeformed* body: for a steady spin Ω, of the centrifugal prestress σ(d₁) with
``K d₁ = Ω² f_c`` — first order in Ω².  The terms it leaves out are of relative order
x = Ω²/ω_c², ω_c the frequency of the modes that carry the centrifugal stretch (the
axial modes of a blade): the classical rotating rod, ``(K − Ω² M_⊥) d = Ω² f_c``, has
its prestress grown by 1/(1 − x) (the exact continuous rod at its root:
2(sec kL − 1)/(kL)², kL = (π/2) Ω/ω_a), without limit as Ω → ω_a.  The present
theory cannot see this itself (its operator ``Λ + D:E + Ω² S_c`` also carries the
geometric stiffening of the stretch by its own tension, of the same order), so the
verdict measures the size of what it leaves out on the modes: the first-order
centrifugal response ``q₁ = Λ⁻¹ r`` (``r`` the modal centrifugal load) is shared among
the axial modes as ``w_j ∝ r_j²/ω_j²``: the modes whose kinetic energy lies mostly
(≥ ½) along the radial direction r̂ from the spin axis to the centre of mass, which
Campbell's output calls axial (every mode counts where the centre of mass lies on the
axis) — the stretch, not the bending a centrifugal load also causes (an offset
antenna's boom), whose prestress is no membrane tension.  The modes, each grown by spin
softening by 1/(1 − x_j) with
x_j = Ω² P_jj/ω_j² (``P_jj = ∫|φ_j⊥|² dm`` its share of motion normal to the axis:
``−D:E = Ω² P``), give

    ε = Σ_{x_j < 1} w_j x_j / (1 − x_j)

(one axial mode: ε = x/(1 − x)).  A spin at or above the frequency of the modes that
carry the stretch (x_j ≥ 1 for modes holding more than half of the weights w: the
rotating rod's prestress has passed its pole, 2(sec kL − 1)/(kL)² → ∞ at Ω = ω_a) has ε
unbounded: a warning, never ok.  Modes with x_j ≥ 1 that hold less than half of the
weights (where the centre of mass lies on the axis every mode counts, the bending modes
below the spin among them) are left out of the sum: the stiffening holds those bending
modes, and the Campbell check judges them.  The axial modes of a part lie far
above its bending modes, so a basis of bending modes misses the stretch (the truncation
check says so, from the stored truncation errors e of the excited sets): where e² > ½
the verdict is "not checked" and names the fix, [modes] static_correction for the sets
it misses (which puts the stretch itself into the basis, with its Rayleigh frequency,
within 0.06 % of ω_a for a uniform rod) or more modes.  Where no axial mode carries
centrifugal load at all (the stretch is missing from the modes but the stored errors do
not say so, or the spin loads nothing along r̂), ε is not measured either: "not
checked" with the same fix, never ε = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexbody.core.model import LOAD_SET_NAMES, FlexibleBodyModel

from . import equations as eqs
from .motion import FrameState

__all__ = ["PrestressGrowth", "prestress_growth"]


@dataclass(frozen=True)
class PrestressGrowth:
    """The size of what the first-order stiffening leaves out at a spin.

    Attributes
    ----------
    spin : float
        Ω [rad/time].
    growth : float
        ε (inf where the stretch's modes are at or below the spin; NaN: not judged).
    stretch_frequency : float
        ω_c: the frequency of one mode with the same ε (NaN: none above the spin).
    missing_share : float or None
        e², the share of the centrifugal response the modes miss (None: not stored).
    missing_sets : tuple of str
        The excited force sets whose static response the modes miss for the most part
        (e² > ½; where ``growth`` is NaN because no axial mode carries load, the excited
        sets with a response): the sets ``[modes] static_correction`` should name.
    passed_share : float
        The share of the weights w of the modes the spin is at or above (x_j ≥ 1);
        more than ½ makes ``growth`` inf.
    """

    spin: float
    growth: float
    stretch_frequency: float
    missing_share: float | None
    missing_sets: tuple[str, ...] = ()
    passed_share: float = 0.0

    @property
    def judged(self) -> bool:
        """False where the modes miss most of the stretch (``growth`` NaN)."""
        return not np.isnan(self.growth)

    def values(self) -> dict[str, object]:
        """The numbers for ``results.h5``."""
        return {
            "peak_spin": self.spin,
            "prestress_growth": self.growth,
            "stretch_frequency": self.stretch_frequency,
            "missing_share": np.nan if self.missing_share is None else self.missing_share,
        }

    def message(self, tolerance: float, rate_unit: str) -> str:
        """One line: ε and what it means against ``tolerance``."""
        at = f"at the peak spin Ω = {self.spin:.6g} {rate_unit}"
        if not self.judged:
            return f"{at} {self._unjudged()}"
        where = (
            f"the modes carry the centrifugal stretch at ω_c = {self.stretch_frequency:.6g} "
            f"(Ω/ω_c = {self.spin / self.stretch_frequency:.3g})"
            if np.isfinite(self.stretch_frequency)
            else "no mode carries centrifugal stretch"
        )
        size = f"{self.growth:.3g}" if np.isfinite(self.growth) else "unbounded"
        head = (
            f"{at} {where}: the first-order stiffening leaves out terms of relative size "
            f"ε = x/(1 − x) = {size}"
        )
        if np.isfinite(self.growth) and self.growth <= tolerance:
            return f"{head}, within the tolerance {tolerance:.2%}"
        if not np.isfinite(self.growth):
            return (
                f"{head}, beyond the tolerance {tolerance:.2%}: the spin is at or above the "
                f"frequency of the modes that carry the stretch ({self.passed_share:.0%} of "
                "it), past the pole of the prestress's growth by spin softening "
                "(1/(1 − Ω²/ω_c²)): the present theory's first-order stiffening has no "
                "meaning there; keep Ω below √(tolerance) × ω_c, or check with `flexbody "
                "reference SCENE.toml -o OUTDIR` (docs/validity.md §6)"
            )
        return (
            f"{head}, beyond the tolerance {tolerance:.2%}: the spin approaches the frequencies "
            "of the modes that carry the stretch (the axial ones), where the prestress grows "
            "by spin softening (1/(1 − Ω²/ω_c²)) and the present theory's stiffening is off "
            "by about ε, the frequencies it sets by up to ≈ ε/2 (more where spin softening "
            "cancels part of the stiffening, as for chordwise modes); keep Ω below "
            "√(tolerance) × ω_c, or check with `flexbody reference SCENE.toml -o OUTDIR` "
            "(docs/validity.md §6)"
        )

    def _unjudged(self) -> str:
        """Why ε is not measured, and the fix."""
        names = ", ".join(f'"{n}"' for n in self.missing_sets)
        fix = (
            f"fix: [modes] static_correction = [{names}] in the model's spec"
            if names
            else "fix: [modes] static_correction for the excited force sets in the model's spec"
        )
        fix += ' (or fidelity = "auto"), which puts the stretch into the basis, or more modes'
        if self.missing_share is not None and self.missing_share > 0.5:
            return (
                f"the modes miss {self.missing_share:.0%} of the centrifugal stretch (see "
                "truncation): the axial frequencies that limit the first-order stiffening "
                "are not in the model, so its error near them (ε = x/(1 − x), x = Ω²/ω_c², "
                f"unbounded as Ω → ω_c) is not measured; {fix}"
            )
        return (
            "no mode of the model carries centrifugal stretch (no mode moving mostly along "
            "the radial direction takes centrifugal load): the axial frequencies that limit "
            "the first-order stiffening are not in the model, so its error near them "
            f"(ε = x/(1 − x), x = Ω²/ω_c²) is not measured; if the spin stretches the body, {fix}"
        )


def _missing_share(
    model: FlexibleBodyModel, coefficients: np.ndarray
) -> tuple[float | None, tuple[str, ...], tuple[str, ...]]:
    """e² of the excited force sets (the largest stored truncation error, squared; a NaN
    error, a zero static response, counts as 0), the sets with e² > ½, and the excited sets
    with a response (a non-zero stored error, or all excited sets where none is stored)."""
    stored = model.build.truncation_errors
    computed = model.load_sets_computed
    excited = [LOAD_SET_NAMES[k] for k in range(12) if coefficients[k] != 0.0 and computed[k]]
    errors = [stored.get(name) for name in excited]
    if not excited or any(e is None for e in errors):
        return None, (), tuple(excited)
    values = [min(float(e), 1.0) if np.isfinite(e) else 0.0 for e in errors]
    over = tuple(n for n, e in zip(excited, values, strict=True) if e**2 > 0.5)
    loaded = tuple(n for n, e in zip(excited, values, strict=True) if e > 0.0)
    return max(values) ** 2, over, loaded


def _radial_shares(model: FlexibleBodyModel, axis: np.ndarray) -> np.ndarray:
    """a_j: each mode's kinetic-energy share along r̂ (1 where the centre of mass is on
    the spin axis, so that r̂ is not defined)."""
    centre = np.asarray(model.first_moment, dtype=float) / float(model.mass)
    radial = centre - (centre @ axis) * axis
    size = float(np.max(np.ptp(model.nodes, axis=0))) if model.nodes.size else 1.0
    if np.linalg.norm(radial) <= 1e-6 * size:
        return np.ones(model.n_modes)
    radial = radial / np.linalg.norm(radial)
    e = np.asarray(model.modal_second_moment, dtype=float)
    diagonal = np.einsum("jjab->jab", e)
    along = np.einsum("a,jab,b->j", radial, diagonal, radial)
    total = np.trace(diagonal, axis1=1, axis2=2)
    return np.where(total > 0, along / np.where(total > 0, total, 1.0), 0.0)


def prestress_growth(model: FlexibleBodyModel, spin_axis, spin: float) -> PrestressGrowth:
    """ε of the module docstring for a steady spin ``spin`` about ``spin_axis`` (B).

    Parameters
    ----------
    model : FlexibleBodyModel
        The modes a scene uses.
    spin_axis : (3,)
    spin : float
        Ω [rad/time], > 0.
    """
    axis = np.asarray(spin_axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    zero = np.zeros(3)
    centripetal = spin**2 * (np.outer(axis, axis) - np.eye(3))
    coefficients = np.concatenate([zero, centripetal.T.ravel()])  # A_1..12 of a steady spin
    share, over, loaded = _missing_share(model, coefficients)
    nan = float("nan")
    if share is not None and share > 0.5:
        return PrestressGrowth(float(spin), nan, nan, share, over)
    terms = eqs.body_terms(model, motion_stiffness=False)
    _, _, r = eqs.prescribed_modal_system(terms, FrameState(zero, zero, axis, zero))
    omega2 = np.asarray(model.omega, dtype=float) ** 2
    positive = omega2 > 0
    energy = np.where(positive, r**2 / np.where(positive, omega2, 1.0), 0.0)
    energy = energy * (_radial_shares(model, axis) >= 0.5)  # the axial modes
    total = float(energy.sum())
    if total <= 0:  # no axial mode carries centrifugal load: ε is not measured, not 0
        return PrestressGrowth(float(spin), nan, nan, share, loaded)
    weight = energy / total
    e = np.asarray(model.modal_second_moment, dtype=float)
    diagonal = np.einsum("jjab->jab", e)
    normal = np.trace(diagonal, axis1=1, axis2=2) - np.einsum("a,jab,b->j", axis, diagonal, axis)
    x = np.where(positive, spin**2 * normal / np.where(positive, omega2, 1.0), np.inf)
    soft = x < 1.0
    passed = float(weight[~soft].sum())
    if passed > 0.5:  # the spin is at or above the stretch's frequency: ε unbounded
        with np.errstate(divide="ignore"):
            pole = np.where(normal > 0, np.sqrt(omega2 / np.where(normal > 0, normal, 1.0)), 0.0)
        heaviest = int(np.argmax(np.where(soft, -1.0, weight)))
        return PrestressGrowth(float(spin), np.inf, float(pole[heaviest]), share, (), passed)
    # x ≥ 1 on a minority of the weight: bending the stiffening holds (the Campbell check's)
    growth = float(np.sum(weight[soft] * x[soft] / (1.0 - x[soft])))
    stretch = spin * float(np.sqrt((1.0 + growth) / growth)) if growth > 0 else nan
    return PrestressGrowth(float(spin), growth, stretch, share, (), passed)
