"""Spinning cantilever frequencies against the Southwell coefficients; tracked modes."""

import numpy as np
import pytest

from flexbody.dynamics.campbell import campbell_frequencies, campbell_modes, write_campbell

from ..reference_models import beam_reference

# Southwell coefficient of the first bending mode of a uniform cantilever
# spinning about an axis through its root, perpendicular to it (closed-form /
# Rayleigh value 1.1933).
SOUTHWELL_1 = 1.193


def _model():
    # chordwise (b2) EI = 1, flapwise (b3) EI = 2: the two families never
    # coincide, so modes can be identified by ordering.
    return beam_reference.cantilever(n_elements=10, n_modes_per_plane=3, ei_chord=1.0, ei_flap=2.0)


def _coefficients(fe, motion_stiffness, spin=0.05):
    f0 = campbell_frequencies(fe.model, [0, 0, 1], [0.0], motion_stiffness=motion_stiffness)[0]
    f = campbell_frequencies(fe.model, [0, 0, 1], [spin], motion_stiffness=motion_stiffness)[0]
    return (f**2 - f0**2) / spin**2


def test_flapwise_mode_follows_southwell():
    # ω² = ω₀² + K Ω² for the out-of-plane (b3) mode, K = 1.193; the FE and the
    # rounding of 1.193 allow 0.2%.
    fe = _model()
    k = _coefficients(fe, True)
    flap_first = int(np.flatnonzero(fe.plane == 2)[0])
    assert abs(k[flap_first] - SOUTHWELL_1) < 0.002 * SOUTHWELL_1


def test_chordwise_mode_follows_southwell_minus_one():
    # In-plane (b2) mode: centrifugal softening −Ω² from D:E plus K Ω².
    fe = _model()
    k = _coefficients(fe, True)
    chord_first = int(np.flatnonzero(fe.plane == 1)[0])
    assert abs(k[chord_first] - (SOUTHWELL_1 - 1.0)) < 0.002 * SOUTHWELL_1


def test_conventional_theory_softens_chordwise_mode():
    # Conventional: ω² = ω₀² − Ω² (chordwise), ω² = ω₀² (flapwise), exactly.
    fe = _model()
    k = _coefficients(fe, False)
    np.testing.assert_allclose(k[fe.plane == 1], -1.0, atol=1e-6)
    np.testing.assert_allclose(k[fe.plane == 2], 0.0, atol=1e-6)


def test_write_campbell(tmp_path):
    """Long CSV: one row per theory, speed and tracked mode; divergent modes are NaN, not 0."""
    import csv

    fe = _model()
    chord_first = int(np.flatnonzero(fe.plane == 1)[0])
    w_chord = fe.model.omega[chord_first]
    speeds = [0.0, 0.5 * w_chord, 1.5 * w_chord]  # the conventional chordwise mode diverges
    speeds = [float(f"{s:.10g}") for s in speeds]  # as written in the CSV
    path = write_campbell(fe.model, [0, 0, 1], None, tmp_path, speeds=speeds)
    assert (tmp_path / "campbell.png").stat().st_size > 0
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == [
        "theory", "spin", "mode", "frequency", "growth_rate", "stable", "direction",
        "axial", "flapwise", "chordwise", "rotation", "continuity",
    ]  # fmt: skip
    assert len(rows) == 2 * 3 * 6
    by_key = {(r["theory"], float(r["spin"]), int(r["mode"])): r for r in rows}
    mode = chord_first + 1  # modes are numbered by ascending frequency at the first speed
    for theory in ("present", "conventional"):
        for spin in speeds:
            row = by_key[(theory, spin, mode)]
            assert row["direction"] == "chordwise"
            assert float(row["chordwise"]) > 0.99
    diverged = by_key[("conventional", speeds[2], mode)]
    assert np.isnan(float(diverged["frequency"]))
    # ω² = ω₀² − Ω² < 0: the pair is ±σ with σ = √(Ω² − ω₀²) (exactly, no coupling here)
    assert float(diverged["growth_rate"]) == pytest.approx(np.sqrt(1.25) * w_chord, rel=1e-6)
    assert diverged["stable"] == "false"
    present = by_key[("present", speeds[2], mode)]
    assert present["stable"] == "true" and float(present["frequency"]) > w_chord
    assert float(present["growth_rate"]) == 0.0


def test_modes_keep_their_identity_through_a_crossing():
    """Chordwise EI = 4 × flapwise: at rest ω_chord,1 = 2 ω_flap,1, but the flapwise mode
    stiffens by K₁ = 1.193 Ω² and the chordwise one by K₁ − 1, so they cross near
    Ω ≈ 2.2 ω_flap,1 (sorted frequency columns swap there); the tracked numbering does not."""
    fe = beam_reference.cantilever(n_elements=10, n_modes_per_plane=3, ei_chord=4.0, ei_flap=1.0)
    flap, chord = int(np.flatnonzero(fe.plane == 2)[0]), int(np.flatnonzero(fe.plane == 1)[0])
    assert (flap, chord) == (0, 1)
    speeds = np.linspace(0.0, 4.0 * fe.model.omega[0], 41)
    res = campbell_modes(fe.model, [0, 0, 1], speeds)
    assert np.all(res.direction[:, flap] == "flapwise")
    assert np.all(res.direction[:, chord] == "chordwise")
    assert res.frequency[0, flap] < res.frequency[0, chord]
    assert res.frequency[-1, flap] > res.frequency[-1, chord]  # they crossed
    assert np.all(np.diff(res.frequency[:, flap]) > 0)
    assert np.all(res.continuity[1:] > 0.9)
    assert np.allclose(
        np.sort(res.frequency, axis=1), campbell_frequencies(fe.model, [0, 0, 1], speeds)
    )


def test_cli_speeds_option(tmp_path, capsys):
    from flexbody.cli import main
    from flexbody.core.model import write_model

    path = write_model(tmp_path / "beam.h5", _model().model)
    base = ["campbell", str(path), "--spin-axis", "0", "0", "1", "-o", str(tmp_path / "c")]
    assert main([*base, "--speeds", "0, 1.5,3"]) == 0
    out = capsys.readouterr().out
    assert "campbell.csv" in out
    spins = {
        line.split(",")[1] for line in (tmp_path / "c" / "campbell.csv").read_text().split()[1:]
    }
    assert spins == {"0", "1.5", "3"}
    for extra, message in (
        (["--speeds", "0,x"], "item 2 ('x') is not a number"),
        (["--speeds", "0,-1"], "finite rate ≥ 0"),
        ([], "either --max-speed or --speeds"),
        (["--speeds", "1", "--max-speed", "2"], "either --max-speed or --speeds"),
        (["--speeds", "1,2", "--n-speeds", "5"], "--n-speeds goes with --max-speed"),
    ):
        assert main([*base, *extra]) == 2
        assert message in capsys.readouterr().err


@pytest.mark.parametrize("motion_stiffness", [True, False])
def test_frequencies_of_many_speeds_equal_the_tracked_modes_sorted(motion_stiffness):
    # campbell_frequencies assembles all speeds at once and skips the tracking; the
    # tracked campbell_modes (one eigenproblem per speed) sorted per row is the same set.
    # Speeds up to 3x the first chordwise frequency: the conventional theory diverges
    # there (Ω > ω₁: NaN), both say where. Tolerance 1e-12 of the largest frequency
    # (the same eigenvalues from LAPACK with and without eigenvectors).
    fe = _model()
    speeds = np.linspace(0.0, 3.0 * float(fe.model.omega[0]), 31)
    got = campbell_frequencies(fe.model, [0, 0, 1], speeds, motion_stiffness=motion_stiffness)
    tracked = campbell_modes(fe.model, [0, 0, 1], speeds, motion_stiffness=motion_stiffness)
    want = np.sort(tracked.frequency, axis=1)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    assert bool(np.any(np.isnan(want))) != motion_stiffness  # the case has what it says
    scale = float(np.nanmax(want))
    assert np.nanmax(np.abs(got - want)) <= 1e-12 * scale
