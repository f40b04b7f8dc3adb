"""The solid antenna with its reflector skin as shells against the all-solid antenna.

The mixed model is meshes/antenna_shell_reflector.toml (+ .py): hub, boom, tip fitting,
yoke and the reflector's backing (rim, ribs, pad) solid (P2 tetrahedra), the 0.75-in
skin a DKT + CST shell on the backing's front face, tied to it by shared nodes.  The
independent reference is the all-solid antenna (meshes/antenna.toml, the skin a P2
layer), both at the same element sizes (12/12/9 in; the shipped solid spec is 9/8/6),
the same materials and moduli.  Numbers (scripts/antenna_shell_study.py prints them,
docs/antenna.md "Solid antenna with a shell reflector" has the table at three sizes):

* both models' **mesh errors** are large (refining one level, 12/12/9 → 9/8/6, moves
  the all-solid f₁ by −1.4 % and f₂, f₃ by +6 %, +12 %: the r = 5 in yoke rod and the
  1.5 in boom plates are coarsely faceted) but common: the same solid parts on the same
  sizes.  The *difference* between the models moves under that refinement by 0.19 %
  (f₁), 0.05 % (f₂), 0.14–0.33 % (f₃–f₅): that is the mesh error of what is compared;
* the **modelling difference** (shell vs 0.75-in solid skin): the shell lies on the
  backing's front face, so the skin's mass sits t/2 = 0.375 in further back (a radial
  shift ≤ 0.375 · ρ/2F ≈ 0.14 in at the aperture's 89-in radius: ≤ 0.1 % of the
  reflector's inertia about b1, hence ≲ 0.1 % in the swing mode), and the skin loses
  its eccentricity t/2 against the rim and ribs (composite bending stiffness of rim +
  skin strip −12 %, of a rib + skin flange up to −27 %).  Modes 1–2 (boom torsion and
  b1–b3 bending, the reflector riding rigidly) see only the first; modes 3–5 (the
  reflector rocking on the post, second bending) also the second, and the one-element
  P2 solid skin is itself too stiff in bending.  Measured at 9/8/6 the difference is
  +0.07 % (f₁), +0.005 % (f₂), −1.3 %, −1.5 %, −2.7 % (f₃–f₅), −0.1 % (f₆);
* tolerances: f₁, f₂ and the spun f₁, f₂ 0.5 % (0.1 % modelling + 0.2 % mesh, with
  margin); f₃–f₆ 4 % (2.7 % modelling + 0.33 % mesh + 1 %), and the shell model softer
  in f₃–f₅ (the lost eccentricity makes it so); the swing mode's spin-stiffening
  balance −(S_D22 + S_D33)₁₁ / (E₂₂ + E₃₃)₁₁ within 1e-3 (0.9611 in both: it is set
  by the clamp, which both share; the reflector's model enters through its mass
  distribution only, 0.3 % of a 4 % deficit) and S₁₁ itself 0.5 %;
* the total mass within 0.5 % (P1-faceted geometry in both; 0.28 %, halving per level);
* the tie covers the backing's footprints exactly: the tied skin nodes are the nodes of
  the skin triangles whose centroid lies in the footprints (rim annulus, pad, ribs:
  planar regions in the b2–b3 plane, from meshes/antenna.py's parameters), and those
  triangles' area equals the footprints' area integrated over the paraboloid within
  3 % (−1.35 %: the 12-in pad disc is faceted by ~12-in triangles — an inscribed
  hexagon loses 17 % of it, 2.2 % of the total — which the annulus's two boundaries
  partly compensate; the surface offset is O(t/F) = 0.3 %);
* against the all-structural assemblage (meshes/antenna_mixed.toml, point clamp at O
  on the spin axis, beam boom): its swing-mode balance is 0.996 — the 3.5 % deficit of
  both solid-hub models is the virial of the 14-in hub face's clamp reactions, not the
  reflector's element family (which moves it by 1e-4).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]
SIZES = {"size_reflector": 12.0, "size_boom": 12.0, "size_hub": 9.0}
SPIN_RATE = math.pi  # rad/s, the antenna scene's Ω about b1
N_MODES = 6


def _spec(name: str, n_modes: int = N_MODES, sizes: dict | None = SIZES):
    from preprocess.spec import spec_from_dict

    data = tomllib.loads((REPO / "meshes" / f"{name}.toml").read_text())
    if sizes:
        data["geometry"]["parameters"].update(sizes)
    data["modes"] = {"count": n_modes}
    return spec_from_dict(data, REPO / "meshes")


@pytest.fixture(scope="module")
def shell():
    """(discretization, model) of the shell-reflector antenna."""
    from preprocess.family import discretize
    from preprocess.pipeline import build_discretization

    spec = _spec("antenna_shell_reflector")
    disc = discretize(spec)
    return disc, build_discretization(disc, spec.modes).model


@pytest.fixture(scope="module")
def solid():
    from preprocess.pipeline import build_model

    return build_model(_spec("antenna"), quiet=True).model


def _spin_terms(model):
    """(stiffening, softening) per Ω² of a spin about b1: −(S_D22 + S_D33), E₂₂ + E₃₃."""
    from dynamics.model import LOAD_SET_NAMES

    s = model.motion_stiffness
    k22, k33 = LOAD_SET_NAMES.index("D_22"), LOAD_SET_NAMES.index("D_33")
    e = model.modal_second_moment
    return -(s[k22] + s[k33]), e[:, :, 1, 1] + e[:, :, 2, 2]


def _spun_frequencies(model, spin_rate: float = SPIN_RATE):
    """Present-theory steady-spin frequencies [Hz]: √eig(Λ + Ω² (−S_D22 − S_D33 − E₂₂ − E₃₃))."""
    stiffening, softening = _spin_terms(model)
    present = np.diag(model.omega**2) + spin_rate**2 * (stiffening - softening)
    return np.sqrt(np.linalg.eigvalsh(present)) / (2 * math.pi)


def _in_footprints(y: np.ndarray, z: np.ndarray, parameters: dict) -> np.ndarray:
    """Whether (y, z) lies in the backing's footprints, projected on the b2–b3 plane.

    The footprints are the union of the rim annulus (aperture radius − rim width to the
    aperture radius), the pad disc and the rib strips (width ``rib_thickness``, inside
    the rim); all are bounded by cylinders ∥ b1 (meshes/antenna.py), so their
    projections are exact planar regions.
    """
    zc, ra = parameters["aperture_center_z"], parameters["aperture_radius"]
    rim, pad, rib = parameters["rim_width"], parameters["pad_radius"], parameters["rib_thickness"]
    r = np.hypot(y, z - zc)  # distance from the aperture centre (0, zc)
    inside = r <= ra
    union = inside & ((r >= ra - rim) | (r <= pad))
    for i in range(parameters["n_ribs"]):
        angle = math.radians(parameters["rib_angle_offset_deg"] + 180.0 * i / parameters["n_ribs"])
        across = np.abs(-math.sin(angle) * y + math.cos(angle) * (z - zc))  # from the rib plane
        union |= inside & (across <= 0.5 * rib)
    return union


def _footprint_area(parameters: dict, n: int = 2001) -> float:
    """Area of the footprints on the paraboloid x = x_v + ρ²/(4F), by midpoint quadrature
    of √(1 + (ρ/2F)²) dy dz over their projection (the skin's back face is offset by t
    from the paraboloid: O(t/F) relative)."""
    zc, ra, f = parameters["aperture_center_z"], parameters["aperture_radius"], parameters["focal_length"]
    h = 2.0 * ra / n
    centres = -ra + h * (np.arange(n) + 0.5)
    y, z = np.meshgrid(centres, zc + centres, indexing="ij")
    slope = np.hypot(y, z) / (2.0 * f)
    return float(np.sum(np.sqrt(1.0 + slope**2) * _in_footprints(y, z, parameters)) * h * h)


def test_skin_is_tied_over_the_backing_footprints(shell):
    import inspect
    import runpy

    disc, _ = shell
    build = runpy.run_path(str(REPO / "meshes" / "antenna.py"))["build"]
    parameters = {k: p.default for k, p in inspect.signature(build).parameters.items()}
    block = next(b for b in disc.constraint_blocks if b.name == "skin_on_backing")
    n_s = disc.n_solid_dofs // 3
    tied = np.unique((block.dependent - 3 * n_s) // 6)
    triangles = disc.body.structure.groups["skin"].cells["triangle"]
    x = disc.body.structure.nodes
    centroid = x[triangles].mean(axis=1)
    on_backing = _in_footprints(centroid[:, 1], centroid[:, 2], parameters)
    a, b, c = (x[triangles[on_backing, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    expected = _footprint_area(parameters)
    print(
        f"\ntied skin nodes {tied.size} of {np.unique(triangles).size}; skin on the backing "
        f"{area:.1f} in², footprints {expected:.1f} in²"
    )
    # conformal: every skin node on a footprint is tied, and no other
    np.testing.assert_array_equal(tied, np.unique(triangles[on_backing]))
    assert area == pytest.approx(expected, rel=0.03)


def test_mass_matches_the_all_solid_antenna(shell, solid):
    _, model = shell
    print(f"\nmass: shell skin {model.mass:.5f}, solid skin {solid.mass:.5f} lbf·s²/in")
    assert model.mass == pytest.approx(solid.mass, rel=5e-3)


def test_frequencies_match_the_all_solid_antenna(shell, solid):
    _, model = shell
    f_shell, f_solid = model.omega / (2 * math.pi), solid.omega / (2 * math.pi)
    print(f"\nf shell skin {np.round(f_shell, 5)} Hz\nf solid skin {np.round(f_solid, 5)} Hz")
    np.testing.assert_allclose(f_shell[:2], f_solid[:2], rtol=5e-3)
    np.testing.assert_allclose(f_shell[2:], f_solid[2:], rtol=0.04)
    assert (f_shell[2:5] < f_solid[2:5]).all()  # the skin's lost eccentricity softens


def test_swing_mode_spin_stiffening_matches(shell, solid):
    _, model = shell
    for m in (model, solid):  # mode 1 is the swing about b1 in both
        assert m.modal_angular_momentum[0, 0] ** 2 / m.inertia[0, 0] > 0.99
    (st_shell, so_shell), (st_solid, so_solid) = _spin_terms(model), _spin_terms(solid)
    balance_shell = st_shell[0, 0] / so_shell[0, 0]
    balance_solid = st_solid[0, 0] / so_solid[0, 0]
    print(f"\nswing mode: −(S_D22 + S_D33)₁₁ {st_shell[0, 0]:.5f} / {st_solid[0, 0]:.5f}, "
          f"balance {balance_shell:.5f} / {balance_solid:.5f}")
    assert st_shell[0, 0] == pytest.approx(st_solid[0, 0], rel=5e-3)
    assert balance_shell == pytest.approx(balance_solid, abs=1e-3)


def test_spun_frequencies_match_and_stay_real(shell, solid):
    _, model = shell
    spun_shell, spun_solid = _spun_frequencies(model), _spun_frequencies(solid)
    print(f"\nspun at Ω = π: shell skin {np.round(spun_shell, 5)}\n"
          f"               solid skin {np.round(spun_solid, 5)} Hz")
    np.testing.assert_allclose(spun_shell[:2], spun_solid[:2], rtol=5e-3)
    np.testing.assert_allclose(spun_shell[2:], spun_solid[2:], rtol=0.04)
    for m in (model, solid):  # Ω > ω₁: the conventional theory has lost mode 1
        _, softening = _spin_terms(m)
        conventional = np.diag(m.omega**2) - SPIN_RATE**2 * softening
        assert np.linalg.eigvalsh(conventional).min() < 0


def test_the_clamp_not_the_reflector_sets_the_swing_balance(shell):
    from preprocess.pipeline import build_model

    _, model = shell
    assemblage = build_model(_spec("antenna_mixed", n_modes=2, sizes=None), quiet=True).model
    st, so = _spin_terms(model)
    st_a, so_a = _spin_terms(assemblage)
    print(f"\nswing balance: solid hub + shell skin {st[0, 0] / so[0, 0]:.4f}, "
          f"assemblage (point clamp) {st_a[0, 0] / so_a[0, 0]:.4f}")
    assert st_a[0, 0] / so_a[0, 0] == pytest.approx(1.0, abs=0.01)
    assert st_a[0, 0] / so_a[0, 0] - st[0, 0] / so[0, 0] > 0.02
