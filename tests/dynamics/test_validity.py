"""Validity verdicts (flexbody/dynamics/validity.py) against answers that do not come from them.

The body is the independent Euler–Bernoulli cantilever of ``beam_reference``
(EI_chord = 1, EI_flap = 2, ρA = 1, L = 1): its conventional-theory in-plane
equation, its Campbell crossing and its static deflection have closed forms.
"""

from __future__ import annotations

import textwrap
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexbody.cli import main
from flexbody.cli.common import EXIT_DIVERGED
from flexbody.core.model import write_model
from flexbody.dynamics import validity
from flexbody.dynamics.motion import FrameState, spin_up_rate
from flexbody.dynamics.simulate import simulate_prescribed

from ..reference_models import beam_reference

SPIN = 1.5  # final spin / ω_chord
RISE = 12.0  # s: slow enough that the present theory stays within 0.15 L
DT = 0.005  # s, also the output spacing


def _beam(modes_per_plane: int = 1):
    return beam_reference.cantilever(
        n_elements=12, n_modes_per_plane=modes_per_plane, ei_chord=1.0, ei_flap=2.0
    )


def _scene(folder: Path, model_path: Path, *, primary_present: bool, compare: bool, rate: float):
    text = f"""
        [scene]
        name = "beam"
        model = "{model_path.name}"
        duration = {RISE + 6.0}
        motion_stiffness = {str(primary_present).lower()}
        compare = {str(compare).lower()}
        [motion]
        type = "spin-up"
        axis = [0.0, 0.0, 1.0]
        final_rate = {rate!r}
        rise_time = {RISE}
        [integrator]
        method = "generalized-alpha"
        dt = {DT}
        [output]
        second_order = false  # the beam model has no second-order matrices
        [[output.points]]
        name = "tip"
        position = [1.0, 0.0, 0.0]
    """
    path = folder / "scene.toml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def _left_scale_time_closed_form(fe, rate: float) -> float:
    """First time |u_tip| > L of the conventional theory's in-plane mode, integrated here.

    Conventional theory (docs/design.md §4, no motion stiffness) for a mode that
    moves along b2 only, spin Ω(t) b3 (Eq. 1), O fixed: D:E_cc = −Ω² (E_cc,yy = 1,
    mass-normalized), gyroscopic ω·g_cc = 0, forcing −D:D_c = −α D_c[y, x], so
    q̈ = −(ω_c² − Ω²) q − α D_c[y, x].  The largest nodal deflection of the
    first mode is at the tip.
    """
    model = fe.model
    c = int(np.flatnonzero(fe.plane == 1)[0])
    w_c, d_yx = model.omega[c], model.modal_first_moment[c, 1, 0]
    tip = float(np.max(np.abs(model.phi[:, 1, c])))

    def rhs(t, y):
        spin, alpha = spin_up_rate(t, rate, RISE)
        return [y[1], -(w_c**2 - spin**2) * y[0] - alpha * d_yx]

    def leaves(t, y):
        return abs(tip * y[0]) - fe.length

    leaves.terminal = True
    sol = solve_ivp(rhs, (0.0, RISE + 6.0), [0.0, 0.0], events=leaves, rtol=1e-10, atol=1e-12)
    return float(sol.t_events[0][0])


def _run(capsys, scene: Path, out: Path) -> tuple[int, str, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # none may escape to the user
        code = main(["run", str(scene), "-o", str(out)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _beam_spinup(folder: Path, *, primary_present: bool, compare: bool):
    """The beam model in a file and a scene spinning it up to 1.5 ω_chord about b3."""
    fe = _beam()
    model_path = write_model(folder / "beam.h5", fe.model)
    rate = SPIN * fe.model.omega[0]
    scene = _scene(folder, model_path, primary_present=primary_present, compare=compare, rate=rate)
    return fe, rate, scene


def test_primary_divergence_stops_with_nonzero_exit(tmp_path: Path, capsys) -> None:
    _, _, scene = _beam_spinup(tmp_path, primary_present=False, compare=False)
    code, out, err = _run(capsys, scene, tmp_path / "out")
    assert code == EXIT_DIVERGED
    assert "error: the primary (conventional) theory diverged" in err
    assert "validity: primary theory diverged" in out
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        v = f["verdicts"]
        assert v.attrs["overall"] == "primary theory diverged" and v.attrs["primary_diverged"]
        assert v["divergence_conventional"].attrs["status"] == "diverged"
        left = float(v["divergence_conventional"].attrs["left_scale_time"])
    # the diverged theory's peaks are said to be the divergence's, not printed as results
    assert f"diverged (left the body's scale at t = {left:.6g} s)" in out


def test_comparison_divergence_exits_zero_with_the_time(tmp_path: Path, capsys) -> None:
    fe, rate, scene = _beam_spinup(tmp_path, primary_present=True, compare=True)
    code, out, err = _run(capsys, scene, tmp_path / "out")
    assert code == 0 and err == ""
    expected = _left_scale_time_closed_form(fe, rate)
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        v = f["verdicts"]
        assert v.attrs["overall"] == "valid" and not v.attrs["primary_diverged"], out
        conv = dict(v["divergence_conventional"].attrs)
        assert conv["status"] == "diverged"
        assert v["divergence_present"].attrs["status"] == "ok"
        # the verdict picks the first output sample past L: within one sample (DT)
        # of the exact crossing, plus generalized-α's phase error (ω dt = 0.018:
        # (ω dt)²/12 ≈ 3e-5 relative per period), far below DT here
        assert conv["left_scale_time"] == pytest.approx(expected, abs=1.5 * DT)
    assert f"at t = {conv['left_scale_time']:.6g}" in out
    assert "(the comparison theory; the primary theory is judged on its own)" in out


def test_campbell_crossings_of_both_theories() -> None:
    # Conventional in-plane stiffness ω_c² − Ω²: zero at Ω = ω_c exactly. Present:
    # ω_c² + (K − 1) Ω² with Southwell K = 1.193 > 1: no crossing at any spin.
    fe = _beam(modes_per_plane=3)
    w_c = fe.model.omega[np.flatnonzero(fe.plane == 1)[0]]
    peak = SPIN * w_c
    conv = validity.campbell_check(fe.model, np.array([0, 0, 1.0]), peak, "conventional", "present")
    # bracket resolution 2·peak / 40⁴ = 2e-6 ω_c
    assert conv.values["crossing_speed"] == pytest.approx(w_c, rel=1e-5)
    assert conv.status == validity.STATUS_WARNING and "comparison theory" in conv.message
    pres = validity.campbell_check(fe.model, np.array([0, 0, 1.0]), peak, "present", "present")
    assert pres.status == validity.STATUS_OK and np.isinf(pres.values["crossing_speed"])
    below = validity.campbell_check(fe.model, np.array([0, 0, 1.0]), 0.9 * w_c, "conventional", "c")
    assert below.status == validity.STATUS_OK and "not passed" in below.message


class _SteadyAcceleration:
    """O accelerates along b2 with a0 = a (1 − cos(π t / T)) / 2 for t < T, then a."""

    def __init__(self, a: float, ramp: float):
        self.a, self.ramp = a, ramp

    def state(self, t: float) -> FrameState:
        s = 0.5 * (1 - np.cos(np.pi * min(t, self.ramp) / self.ramp))
        zero = np.zeros(3)
        return FrameState(zero, np.array([0.0, self.a * s, 0.0]), zero, zero)


@pytest.mark.parametrize("tip_over_length", [0.05, 0.30])
def test_large_deflection_warning(tip_over_length: float) -> None:
    # Uniform inertia load ρA a along b2: static tip deflection a L⁴ / (8 EI) (EB).
    fe = _beam(modes_per_plane=4)
    a = 8.0 * tip_over_length  # EI = ρA = L = 1
    period = 2 * np.pi / fe.model.omega[0]
    res = simulate_prescribed(
        fe.model, _SteadyAcceleration(a, 5 * period), 12 * period, damping_ratio=0.7, dt=0.01
    )
    size, basis = validity.body_size(fe.model.nodes, fe.model.phi, fe.model.psi)
    assert size == pytest.approx(fe.length) and basis == "distance from the clamp"
    deflection = validity.max_nodal_deflection(fe.model.phi, res.q)
    # 4 modes carry the tip's static deflection to < 0.1 %; ζ = 0.7 and a ramp of
    # 5 periods leave < 0.1 % overshoot: 1 % covers both
    assert deflection[-1] == pytest.approx(tip_over_length * fe.length, rel=0.01)
    check = validity.range_check(res.t, deflection, size, "present")
    assert check.values["peak_fraction"] == pytest.approx(tip_over_length, rel=0.01)
    expected = validity.STATUS_WARNING if tip_over_length > 0.15 else validity.STATUS_OK
    assert check.status == expected


def _chain(n: int = 30):
    """A fixed-free spring-mass chain with uneven springs and masses (K, M SPD)."""
    rng = np.random.default_rng(7)
    k = 1.0 + rng.random(n)
    m = 0.5 + rng.random(n)
    stiffness = np.diag(k + np.r_[k[1:], 0.0]) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    return stiffness, np.diag(m)


def test_truncation_error_for_fewer_modes_matches_the_direct_solution() -> None:
    from scipy.linalg import eigh

    stiffness, mass = _chain()
    lam, phi = eigh(stiffness, mass)  # mass-normalized
    loads = np.column_stack([-mass @ np.ones(30), -mass @ np.linspace(0, 1, 30) ** 3])
    exact = np.linalg.solve(stiffness, loads)

    def direct(n):  # ‖d − Φ Φᵀ M d‖_K / ‖d‖_K, as flexbody.preprocess.truncation defines it
        res = exact - phi[:, :n] @ (phi[:, :n].T @ mass @ exact)
        num = np.einsum("ij,ij->j", res, stiffness @ res)
        return np.sqrt(num / np.einsum("ij,ij->j", exact, stiffness @ exact))

    nu = 10
    stored = direct(nu)
    forcing = phi[:, :nu].T @ loads
    for n in (1, 3, 10):
        got = validity.scene_truncation_errors(np.sqrt(lam[:nu]), forcing, stored, n)
        np.testing.assert_allclose(got, direct(n), rtol=1e-10, atol=1e-12)  # round-off
    errors = validity.scene_truncation_errors(np.sqrt(lam[:nu]), forcing, stored, 1)
    check = validity.truncation_check(["a0_1", "D_11"], errors, 0.01, 1, nu)
    assert check.status == validity.STATUS_WARNING and "a0_1" in check.message
    ok = validity.truncation_check(["a0_1"], direct(30)[:1], 0.01, 30, 30)
    assert ok.status == validity.STATUS_OK


@pytest.mark.parametrize("n_points, n_targets", [(1, 1), (37, 5), (300, 40)])
def test_nearest_distances_without_a_tree_match_scipy(n_points: int, n_targets: int) -> None:
    """The body size's direct pair search (below 4e6 pairs) and the output points' node
    spacing (one point against all nodes) against scipy's k-d tree, the independent
    answer they replaced: equal to round-off (1e-14 relative: the same distances, summed
    coordinate by coordinate instead of in the tree's order)."""
    from scipy.spatial import cKDTree

    from flexbody.dynamics.point_snap import SNAP_SHARE, far_snapped_points
    from flexbody.dynamics.scene import OutputPoint

    rng = np.random.default_rng(n_points + n_targets)
    points = rng.uniform(-2.0, 3.0, (n_points, 3))
    targets = rng.uniform(-1.0, 1.0, (n_targets, 3))
    expected = float(np.max(cKDTree(targets).query(points)[0]))
    got = validity._largest_nearest_distance(points, targets)
    assert got == pytest.approx(expected, rel=1e-14)
    # above the pair limit the tree itself answers
    assert validity._DIRECT_PAIRS < 5_000 * 1_000
    nodes = np.vstack([points, targets])
    spacing = cKDTree(nodes).query(nodes, k=2)[0][:, 1]
    for i in range(0, nodes.shape[0], max(1, nodes.shape[0] // 7)):
        # a point whose snap distance lies just above (just below) its node's spacing is
        # (is not) reported far: the spacing is the tree's second-nearest distance
        allowance_floor = SNAP_SHARE * float(np.linalg.norm(np.ptp(nodes, axis=0)))
        allowance = max(float(spacing[i]), allowance_floor)
        for factor, far in ((1.0 + 1e-9, True), (1.0 - 1e-9, False)):
            point = OutputPoint(f"p{i}", nodes[i], i, nodes[i], allowance * factor)
            result = far_snapped_points([point], nodes)
            assert (result.names == (f"p{i}",)) is far, (i, factor)
            if far:
                assert result.spacings[0] == pytest.approx(spacing[i], rel=1e-14)
