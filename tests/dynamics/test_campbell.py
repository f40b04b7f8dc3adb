"""Spinning cantilever frequencies against the Southwell coefficients."""

import numpy as np

from dynamics.campbell import campbell_frequencies, write_campbell

from . import beam_reference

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
    fe = _model()
    path = write_campbell(fe.model, [0, 0, 1], 5.0, tmp_path, n_speeds=6)
    lines = path.read_text().splitlines()
    assert lines[0] == "spin,theory," + ",".join(f"f{i}" for i in range(1, 7))
    assert len(lines) == 1 + 2 * 6
    assert (tmp_path / "campbell.png").stat().st_size > 0
    rows = [line.split(",") for line in lines[1:]]
    assert {r[1] for r in rows} == {"present", "conventional"}
    for r in rows:
        freqs = np.array(r[2:], dtype=float)
        assert np.all(np.diff(freqs) >= 0)
