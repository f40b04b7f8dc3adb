"""``flexbody sweep``: grid parsing, consistency with single runs, the divergence boundary,
sweep.csv, sweep.h5 and the one-line refusals.

The body is the classic spin-up beam (meshes/spin_beam_krb.toml, built from its spec:
L = 10 m, E = 7e10 Pa, ρ = 3000 kg/m³, A = 4e-4 m², I = 2e-7 m⁴, Euler–Bernoulli).

- Consistency: every grid point equals ``run_scene`` of the same scene, peaks to 1e-10
  relative (round-off: the batched loop eliminates without row exchanges), the same
  divergence verdict and the same failed verdicts; Ω = 4 and 10 rad/s among them.
- The outside answer: the conventional theory's in-plane stiffness is ω₁² − Ω², so its
  divergence boundary lies at Ω = ω₁ = 1.8751² √(EI/(ρA L⁴)) = 3.7977 rad/s (the
  Euler–Bernoulli closed form) for every rise time; the sweep must put it within one
  grid step.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from flexbody.cli import main
from flexbody.core.errors import SceneError
from flexbody.dynamics import sweep as sweep_module
from flexbody.dynamics.results import run_scene
from flexbody.dynamics.sweep import plan_sweep, run_sweep
from flexbody.dynamics.sweep_deflection import DeflectionBounds, sample_bounds
from flexbody.dynamics.sweep_grid import MAX_COUNT, parse_vary

from ..reference_models import beam_reference

REPO = Path(__file__).resolve().parents[2]
L, E, RHO, AREA, INERTIA = 10.0, 7.0e10, 3000.0, 4.0e-4, 2.0e-7
#: Euler–Bernoulli first cantilever frequency, β₁L = 1.8751040687.
OMEGA1 = 1.8751040687**2 * math.sqrt(E * INERTIA / (RHO * AREA * L**4))

SCENE = """\
[scene]
name = "krb_sweep"
model = "krb.h5"
duration = {duration}
n_modes = {n_modes}
motion_stiffness = true
compare = true

[motion]
type = "spin-up"
axis = [0.0, 0.0, 1.0]
final_rate = 4.0
rise_time = 15.0

[integrator]
dt = {dt}

[[output.points]]
name = "tip"
position = [10.0, 0.0, 0.0]
"""


@pytest.fixture(scope="module")
def beam(tmp_path_factory) -> Path:
    """A folder with the classic beam's model (built from its spec) and a scene."""
    from flexbody.preprocess.pipeline import build_model
    from flexbody.preprocess.spec import load_spec

    folder = tmp_path_factory.mktemp("krb")
    spec = load_spec(REPO / "meshes" / "spin_beam_krb.toml")
    build_model(spec, folder / "krb.h5", quiet=True, output_points=[[L, 0.0, 0.0]])
    (folder / "scene.toml").write_text(SCENE.format(duration=20.0, n_modes=4, dt=0.005))
    return folder


def _cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


# ------------------------------------------------------------------ grid
def test_specs_parse_to_their_values() -> None:
    assert parse_vary("motion.final_rate=-10:10:5", "spin-up").values == (-10, -5, 0, 5, 10)
    log = parse_vary("motion.rise_time=log:1:100:3", "spin-up").values
    assert log == pytest.approx((1.0, 10.0, 100.0), rel=1e-14)
    assert parse_vary("scene.n_modes=2,4,8", "spin-up").values == (2, 4, 8)
    assert parse_vary("scene.n_modes=2:8:4", "spin-up").values == (2, 4, 6, 8)
    assert parse_vary("motion.axis=[0,0,1];[0,1,-1]", "spin-up").values == (
        [0.0, 0.0, 1.0],
        [0.0, 1.0, -1.0],
    )
    assert parse_vary("scene.compare=true,false", "spin-up").values == (True, False)


# ------------------------------------------------------------------ consistency
def test_every_point_equals_its_scene_run_alone(beam: Path) -> None:
    plan = plan_sweep(
        beam / "scene.toml",
        ["motion.final_rate=0,2,4,10", "motion.rise_time=5,15", "scene.damping_ratio=0,0.01"],
    )
    result = run_sweep(plan)
    assert result.info["batched_runs"] == len(result.runs) == 32
    alone = run_sweep(plan, batched=False)
    by_key = {(r.index, r.theory): r for r in alone.runs}
    for run in result.runs:
        scene = plan.scenes[run.index]
        single = run_scene(scene).runs[run.theory]
        peak = float(single.peak_displacement[0])
        assert run.peaks["tip"] == pytest.approx(peak, rel=1e-10, abs=1e-300), run.values
        assert by_key[(run.index, run.theory)].peaks["tip"] == pytest.approx(peak, rel=1e-13)
        verdicts = run_scene(scene).verdicts
        failed = tuple(
            c.name
            for c in verdicts.checks
            if c.theory in (run.theory, "all") and c.status in ("warning", "diverged")
        )
        assert run.failed == failed, (run.values, run.theory)
        diverged = any(
            c.name == "divergence" and c.theory == run.theory and c.status == "diverged"
            for c in verdicts.checks
        )
        assert run.diverged == diverged
    # Ω = 4 and 10 rad/s, both above ω₁: the present theory bounded, the conventional not
    for run in result.runs:
        if run.values["motion.final_rate"] in (4, 10):
            assert run.diverged == (run.theory == "conventional")


@pytest.mark.parametrize(
    ("theory", "planar"), [("present", False), ("conventional", False), ("present", True)]
)
def test_batched_kernel_equals_the_single_scene_kernel(
    beam: Path, theory: str, planar: bool
) -> None:
    """The batched loop, which forms G, K and r from the frame's motion itself, against
    the single-scene loop fed with the engine's own coefficient tables
    (``prescribed_modal_system_terms``) of the same motions: random a0, α, ω histories of
    3 scenes on the beam's 4 modes, 6 steps (or 3 planar spin-ups about b3 of a beam whose
    bending planes differ, which never couple its in-plane and out-of-plane modes: the
    loop skips those zeros); as plain
    Python (no numba needed) and compiled.  Tolerance 1e-12 relative: the same sums in
    another order."""
    from flexbody.core.model import read_model
    from flexbody.dynamics import equations as eqs
    from flexbody.dynamics import sweep_kernel
    from flexbody.dynamics.kinematics import FrameHistory
    from flexbody.dynamics.step_kernel import generalized_alpha_steps

    if planar:  # bending planes of different stiffness: modes of one plane each
        model = beam_reference.cantilever(n_elements=8, n_modes_per_plane=2, ei_flap=3.0).model
    else:
        model = read_model(beam / "krb.h5").select_modes(np.arange(4))
    terms = eqs.body_terms(model, motion_stiffness=theory == "present", damping_ratio=0.0)
    rng = np.random.default_rng(3)
    nu, nb, m = 4, 3, 6
    histories = [
        FrameHistory(*(rng.normal(size=(m, 3)) * scale for scale in (0.5, 0.3, 0.4, 0.2)))
        for _ in range(nb)
    ]
    for s in range(nb) if planar else [1]:  # a planar spin-up: only ω₃, α₃
        histories[s] = FrameHistory(
            *(np.zeros((m, 3)) for _ in range(2)),
            np.outer(np.linspace(0.1, 0.6 + s, m), [0, 0, 1.0]),
            np.outer(np.linspace(0.3, 0.2 * s, m), [0, 0, 1.0]),
        )
    g_diag = np.abs(rng.normal(size=(nu, nb))) * 0.1
    h = np.full(m, 0.01)
    params = np.array([0.421, 0.474, 0.553, 0.276])
    bases = sweep_kernel.frame_bases(terms)
    limits = DeflectionBounds(model.phi)
    table = sweep_kernel.frame_table(histories)
    active = sweep_kernel.active_monomials(bases, np.any(table != 0.0, axis=(0, 2)))
    pattern = sweep_kernel.fill_pattern(bases, active[0], active[1])
    assert (0 in pattern) == planar
    compiled = sweep_kernel.compiled_batched_steps()
    outs = []
    for kernel in [sweep_kernel.batched_frame_steps] + ([compiled] if compiled else []):
        x = np.zeros((3 * nu, nb))
        out = np.zeros((nb, m, nu))
        known = np.zeros((nb, m, 3))
        flags = np.zeros(nb, dtype=np.int64)
        kernel(
            g_diag,
            bases.g_frame,
            bases.k_const,
            bases.k_frame,
            bases.r_frame,
            *active,
            pattern,
            table,
            np.zeros((0, 5)),
            np.zeros(nb, dtype=np.int64),
            np.zeros((1, 3, 1)),
            h,
            params,
            x,
            np.arange(m, dtype=np.int64),
            out,
            flags,
            limits.reach,
            np.ascontiguousarray(limits.star),  # the C loop reads C-contiguous arrays only
            limits.norm,
            known,
        )
        outs.append(out)
        assert not flags.any()
        for s in range(nb):  # the deflection bounds at the kept samples
            expected = sample_bounds(limits, out[s])
            assert np.allclose(known[s], expected, rtol=1e-12, atol=1e-300)
    for s in range(nb):
        system = eqs.prescribed_modal_system_terms(terms, histories[s])
        x = np.zeros(3 * nu)
        out = np.zeros((m, 3 * nu))
        generalized_alpha_steps(
            np.diag(g_diag[:, s]),
            system.g_coef,
            system.g_basis,
            system.k_const,
            system.k_coef,
            system.k_basis,
            system.r,
            h,
            params,
            x,
            np.arange(m, dtype=np.int64),
            out,
        )
        scale = np.abs(out[:, :nu]).max()
        assert scale > 0
        for batched in outs:
            assert np.allclose(batched[s], out[:, :nu], rtol=1e-12, atol=1e-12 * scale)


def test_motion_frame_table_is_the_frame_history_bit_for_bit() -> None:
    """Spin-ups of shared and distinct rise times (and a constant spin) at times before,
    inside and after the rise: the batch's table equals each motion's own history."""
    from flexbody.dynamics import sweep_kernel
    from flexbody.dynamics.kinematics import frame_history
    from flexbody.dynamics.motion import ConstantRates, SpinUp

    t = np.linspace(-0.5, 25.0, 997)
    motions = [
        SpinUp(axis=[0.0, 0.0, 1.0], final_rate=4.0, rise_time=15.0),
        SpinUp(axis=[0.0, 0.0, 1.0], final_rate=-2.5, rise_time=15.0),
        SpinUp(axis=[1.0, 2.0, -0.5], final_rate=0.3, rise_time=15.0),
        SpinUp(axis=[0.0, 1.0, 0.0], final_rate=7.0, rise_time=3.7),
        ConstantRates(velocity=[1.0, 0.0, 0.5], angular_velocity=[0.0, 0.2, 0.3]),
    ]
    table = sweep_kernel.motion_frame_table(motions, t)
    expected = sweep_kernel.frame_table([frame_history(m, t) for m in motions])
    assert table.shape == (997, 9, 5)
    assert np.array_equal(table, expected)


def test_spin_ups_formed_in_the_loop_equal_their_table(beam: Path) -> None:
    """Spin-ups (two rise times, one shared) whose frames the loop forms itself give the
    same q as the loop fed with their frame table, bit for bit; the steps' times lie
    before, inside and after the rises."""
    from flexbody.core.model import read_model
    from flexbody.dynamics import equations as eqs
    from flexbody.dynamics import sweep_kernel
    from flexbody.dynamics.motion import SpinUp

    model = read_model(beam / "krb.h5").select_modes(np.arange(4))
    terms = eqs.body_terms(model, motion_stiffness=True, damping_ratio=0.01)
    motions = [
        SpinUp(axis=[0.0, 0.0, 1.0], final_rate=4.0, rise_time=0.05),
        SpinUp(axis=[0.0, 0.0, 1.0], final_rate=-2.0, rise_time=0.05),
        SpinUp(axis=[0.0, 1.0, 1.0], final_rate=3.0, rise_time=0.02),
    ]
    nu, nb, m = 4, 3, 40
    h = np.full(m, 0.002)
    t = np.arange(m) * 0.002 - 0.001
    bases = sweep_kernel.frame_bases(terms)
    limits = DeflectionBounds(model.phi)
    excited = np.array([False] * 3 + [True] * 6)
    active = sweep_kernel.active_monomials(bases, excited)
    pattern = sweep_kernel.fill_pattern(bases, active[0], active[1])
    common = (np.tile(terms.damping[:, None], (1, nb)), bases.g_frame, bases.k_const)
    common += (bases.k_frame, bases.r_frame, *active, pattern)
    params = np.array([0.421, 0.474, 0.553, 0.276])
    kernels = [sweep_kernel.batched_frame_steps, sweep_kernel.compiled_batched_steps()]
    for kernel in [k for k in kernels if k is not None]:
        outs = []
        for spin in (False, True):
            if spin:
                extra = (np.zeros((1, 9, nb)), *sweep_kernel.spin_up_tables(motions, t))
            else:
                table = sweep_kernel.motion_frame_table(motions, t)
                extra = (table, np.zeros((0, 5)), np.zeros(nb, dtype=np.int64), np.zeros((1, 3, 1)))
            x = np.zeros((3 * nu, nb))
            out = np.zeros((nb, m, nu))
            flags = np.zeros(nb, dtype=np.int64)
            slot = np.arange(m, dtype=np.int64)
            star = np.ascontiguousarray(limits.star)  # the C loop reads C-contiguous only
            tail = (limits.reach, star, limits.norm, np.zeros((nb, m, 3)))
            kernel(*common, *extra, h, params, x, slot, out, flags, *tail)
            outs.append(out)
        assert np.abs(outs[0]).max() > 0
        assert np.array_equal(outs[0], outs[1])


def test_frame_bases_regroup_the_engine_system(beam: Path) -> None:
    """G, K, r from the twelve monomials equal ``modal_system_matrices`` at random states
    (1e-13 relative: integer combinations of the same matrices)."""
    from flexbody.core.model import read_model
    from flexbody.dynamics import equations as eqs
    from flexbody.dynamics import sweep_kernel
    from flexbody.dynamics.kinematics import FrameHistory

    model = read_model(beam / "krb.h5")
    terms = eqs.body_terms(model, motion_stiffness=True, damping_ratio=0.02)
    rng = np.random.default_rng(7)
    history = FrameHistory(*(rng.normal(size=(5, 3)) for _ in range(4)))
    g, k, r = eqs.modal_system_matrices(eqs.prescribed_modal_system_terms(terms, history))
    bases = sweep_kernel.frame_bases(terms)
    table = sweep_kernel.frame_table([history])[:, :, 0]
    w = table[:, 6:9]
    mu = np.column_stack(
        [table[:, :6], w * w, w[:, 0] * w[:, 1], w[:, 1] * w[:, 2], w[:, 2] * w[:, 0]]
    )
    assert np.array_equal(sweep_kernel.monomials(table), mu)
    k_ours = bases.k_const + np.einsum("nm,mab->nab", mu, bases.k_frame)
    g_ours = np.diag(terms.damping) + np.einsum("na,aij->nij", w, bases.g_frame)
    r_ours = mu @ bases.r_frame
    assert np.allclose(k_ours, k, rtol=0, atol=1e-13 * np.abs(k).max())
    assert np.allclose(g_ours, g, rtol=0, atol=1e-13 * np.abs(g).max())
    assert np.allclose(r_ours, r, rtol=0, atol=1e-13 * np.abs(r).max())


# ------------------------------------------------------------------ the outside answer
def test_conventional_divergence_boundary_is_the_first_frequency(beam: Path) -> None:
    """Ω/ω₁ = 0.825 … 1.175 (step 0.05) for rise times 5, 10, 20 s, 15 s after the rise:
    the conventional theory diverges exactly above ω₁, the present theory nowhere."""
    (beam / "boundary.toml").write_text(SCENE.format(duration=40.0, n_modes=2, dt=0.02))
    ratios = np.arange(0.825, 1.2, 0.05)
    rates = ",".join(repr(float(r * OMEGA1)) for r in ratios)
    plan = plan_sweep(
        beam / "boundary.toml",
        [f"motion.final_rate={rates}", "motion.rise_time=5,10,20", "scene.duration=40"],
    )
    for rise in (5, 10, 20):
        runs = [r for r in run_sweep(plan).runs if r.values["motion.rise_time"] == rise]
        conventional = {
            r.values["motion.final_rate"] / OMEGA1: r.diverged
            for r in runs
            if r.theory == "conventional"
        }
        assert [conventional[k] for k in sorted(conventional)] == [r > 1 for r in ratios]
        assert not any(r.diverged for r in runs if r.theory == "present")


# ------------------------------------------------------------------ files
def test_sweep_csv_columns_and_histories(beam: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    code, stdout, err = _cli(
        capsys,
        "sweep",
        str(beam / "scene.toml"),
        "--vary",
        "motion.final_rate=-10:10:3",
        "--vary",
        "motion.axis=[0,0,1];[0,1,0]",
        "-o",
        str(out),
        "--keep-histories",
    )
    assert code == 0, err
    assert "estimated" in err and "6 points (3 × 2), 12 runs" in err
    with open(out / "sweep.csv", newline="") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == [
        "motion.final_rate",
        "motion.axis",
        "theory",
        "tip_peak",
        "tip_peak_mises",  # the model has beam stress shapes at the tip
        "diverged",
        "diverged_at",
        "verdicts",
    ]
    assert len(rows) == 13
    first = dict(zip(rows[0], rows[1], strict=True))
    assert first["motion.final_rate"] == "-10.0" and first["motion.axis"] == "[0.0, 0.0, 1.0]"
    assert first["theory"] == "present" and first["diverged"] == "false"
    # the 4 bending modes miss D_11's stretch (100 %): a beam model's truncation verdict
    # was "not checked" before its zero-response errors were read (docs/validity.md §4)
    assert first["diverged_at"] == "" and first["verdicts"] == "truncation"
    assert first["tip_peak_mises"] == "nan"  # an explicit section without cy, cz
    second = dict(zip(rows[0], rows[2], strict=True))
    assert second["theory"] == "conventional" and second["diverged"] == "true"
    assert 0 < float(second["diverged_at"]) < 20
    assert second["verdicts"] == "campbell;divergence;deflection_range;truncation"
    assert not (out / "sweep.png").exists()  # the axis is no map axis
    with h5py.File(out / "sweep.h5", "r") as f:
        assert list(f.attrs["keys"]) == ["motion.final_rate", "motion.axis"]
        q = f["000000/present/q"][()]
        u = f["000000/present/point_displacement"][()]
    plan = plan_sweep(beam / "scene.toml", ["motion.final_rate=-10", "motion.axis=[0,0,1]"])
    single = run_scene(plan.scenes[0]).runs["present"]
    assert np.allclose(q, single.result.q, rtol=0, atol=1e-10 * np.abs(single.result.q).max())
    assert float(np.max(np.linalg.norm(u, axis=2))) == pytest.approx(
        float(first["tip_peak"]), rel=1e-15
    )


def test_one_key_map_is_drawn(beam: Path, tmp_path: Path, capsys) -> None:
    code, _, err = _cli(
        capsys,
        "sweep",
        str(beam / "scene.toml"),
        "--vary",
        "motion.final_rate=0:10:3",
        "-o",
        str(tmp_path / "o"),
    )
    assert code == 0, err
    assert (tmp_path / "o" / "sweep.png").stat().st_size > 10_000


# ------------------------------------------------------------------ refusals
@pytest.mark.parametrize(
    ("vary", "expected"),
    [
        (["motion.final_rat=0:4:3"], "did you mean motion.final_rate?"),
        (["final_rate=0:4:3"], "name the key with its table"),
        (["motion.final_rate=4:4:3"], "is empty (start = stop)"),
        (["motion.final_rate=0:4:0"], "count 0 gives no value"),
        ([f"motion.final_rate=0:4:{MAX_COUNT + 1}"], "the grid would take about"),
        (["scene.n_modes=2,12"], "12 modes would need another model"),
        (["scene.model=a.h5,b.h5"], "would need another model file"),
        (["motion.final_rate=0:4:3", "motion.final_rate=1,2"], "the key is varied twice"),
        (["motion.rise_time=-1,2"], "grid point motion.rise_time=-1"),
        (["motion.final_rate=0:1:10000", "motion.rise_time=1:2:10000"], "above the maximum 100000"),
        (["motion.final_rate=log:-1:10:3"], "a log range needs two ends of the same sign"),
    ],
)
def test_bad_vary_is_one_line(beam: Path, tmp_path: Path, capsys, vary, expected) -> None:
    argv = ["sweep", str(beam / "scene.toml"), "-o", str(tmp_path / "o")]
    for item in vary:
        argv += ["--vary", item]
    code, out, err = _cli(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0] and "fix:" in lines[0], err
    assert not (tmp_path / "o" / "sweep.csv").exists()


def test_histories_larger_than_memory_are_refused(beam: Path, monkeypatch) -> None:
    monkeypatch.setattr(sweep_module.step_limit, "available_memory", lambda: 10**6)
    with pytest.raises(SceneError, match="histories need about .* GB, more than 50% of"):
        plan_sweep(beam / "scene.toml", ["motion.final_rate=0:4:3"], keep_histories=True)


def test_flagged_runs_are_rerun_alone(beam: Path, monkeypatch) -> None:
    """A run whose elimination meets a small pivot is run again on the pivoting single-run
    path: with the plain-Python loop and a pivot floor no pivot passes, every run is
    flagged, and the results are those of the runs alone."""
    from flexbody.dynamics import sweep_kernel

    (beam / "short.toml").write_text(SCENE.format(duration=1.0, n_modes=4, dt=0.01))
    plan = plan_sweep(beam / "short.toml", ["motion.final_rate=2,6"])
    monkeypatch.setattr(sweep_kernel, "PIVOT_FLOOR", 1e9)
    monkeypatch.setattr(
        sweep_kernel, "compiled_batched_steps", lambda: sweep_kernel.batched_frame_steps
    )
    result = run_sweep(plan)
    assert result.info["flagged_runs"] == len(result.runs) == 4
    assert all(run.kernel in ("c", "numba", "numpy") for run in result.runs)
    alone = {(r.index, r.theory): r for r in run_sweep(plan, batched=False).runs}
    for run in result.runs:
        assert run.peaks == alone[(run.index, run.theory)].peaks
        assert run.failed == alone[(run.index, run.theory)].failed
