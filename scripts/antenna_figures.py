"""Figures of the antenna case: the paper's Fig. 2 and the first mode shapes.

Usage::

    python scripts/antenna_figures.py [--results out/antenna_spinup/results.h5]
        [--model out/antenna.h5] [--out docs/figures] [--modes 4]
    python scripts/antenna_figures.py --mixed      # the shell/beam/mass model

Writes ``<prefix>_fig2.png`` (prefix ``antenna``, or ``antenna_mixed`` with
``--mixed``) — the elastic displacement along b2 of the output
point (the paper's node 572) against time, present theory solid, conventional
theory dashed, on the present theory's scale, with a second panel of |u₂| on a
log scale that shows the conventional theory's unbounded growth — and
``<prefix>_mode<j>.png`` for the first modes: deformed node positions (3-D
scatter) coloured by |φ_j|, over the undeformed body in grey.

Needs h5py, numpy and matplotlib only (runs without FEniCSx).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import h5py
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["fig2", "main", "mode_figure"]

REPO = Path(__file__).resolve().parents[1]


def fig2(
    results: str | Path,
    output: str | Path,
    point: int = 0,
    component: int = 1,
    label: str = "solid model",
) -> dict:
    """Plot one displacement component of one output point for both theories.

    Parameters
    ----------
    results : path
        ``results.h5`` of a scene run with ``compare = true``.
    output : path
        PNG to write.
    point : int
        Output point index (scene order).
    component : int
        0, 1, 2 for b1, b2, b3.
    label : str
        What model it is, for the title.

    Returns
    -------
    dict
        Peaks: ``{"present": (t, u), "conventional": (t, u), "node": ..., ...}``.
    """
    axis_name = ("b1", "b2", "b3")[component]
    with h5py.File(results, "r") as f:
        unit = f.attrs.get("unit_length", "")
        name = f["points/name"][point]
        name = name.decode() if isinstance(name, bytes) else str(name)
        node = int(f["points/node_index"][point])
        position = f["points/node_position"][point]
        curves = {}
        for theory in ("present", "conventional"):
            if theory in f:
                g = f[theory]
                curves[theory] = (g["t"][:], g["point_displacement"][:, point, component])
        motion = dict(f["motion"].attrs)
    if "present" not in curves:
        raise SystemExit(f"{results}: no present-theory run in it")
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 2])
    styles = {
        "present": dict(color="C0", linestyle="-", label="present theory (motion stiffness)"),
        "conventional": dict(color="C3", linestyle="--", label="conventional theory"),
    }
    t_p, u_p = curves["present"]
    peak = float(np.abs(u_p).max())
    summary = {"node": node, "position": position.tolist()}
    for theory, (t, u) in curves.items():
        top.plot(t, u, **styles[theory])
        bottom.semilogy(t, np.maximum(np.abs(u), 1e-6), **styles[theory])
        i = int(np.abs(u).argmax())
        summary[theory] = (float(t[i]), float(u[i]))
    limit = 1.5 * peak
    top.set_ylim(-limit, limit)
    if "conventional" in curves:
        t_c, u_c = curves["conventional"]
        off = np.nonzero(np.abs(u_c) > limit)[0]
        if off.size:
            top.annotate(
                f"conventional leaves the plot at t = {t_c[off[0]]:.1f} s\n"
                f"(|u| = {np.abs(u_c).max():.2g} {unit} at t = {t_c[-1]:.0f} s)",
                xy=(t_c[off[0]], np.sign(u_c[off[0]]) * limit),
                xytext=(0.55, 0.12),
                textcoords="axes fraction",
                arrowprops=dict(arrowstyle="->", color="C3"),
                color="C3",
            )
    rate = motion.get("final_rate", float("nan"))
    rise = motion.get("rise_time", float("nan"))
    top.set_title(
        f"Paraboloidal antenna ({label}), f₁ = 0.433 Hz, Ω = {rate / (2 * np.pi):.3g} Hz, "
        f"T = {rise:g} s\n{name}: node {node} at ({position[0]:.1f}, {position[1]:.1f}, "
        f"{position[2]:.1f}) {unit}",
        fontsize=10,
    )
    top.set_ylabel(f"elastic displacement along {axis_name} [{unit}]")
    top.axvline(rise, color="0.6", linewidth=0.8)
    top.grid(alpha=0.3)
    top.legend(loc="upper right", fontsize=9)
    bottom.set_ylabel(f"|u along {axis_name}| [{unit}]")
    bottom.set_xlabel("time [s]")
    bottom.axvline(rise, color="0.6", linewidth=0.8)
    bottom.grid(alpha=0.3, which="both")
    bottom.set_ylim(1e-4, None)
    fig.savefig(output, dpi=120)
    return summary


def mode_figure(model: str | Path, mode: int, output: str | Path, scale_fraction=0.08) -> float:
    """3-D scatter of the deformed nodes of one mode, coloured by |φ|.

    Parameters
    ----------
    model : path
        Model file (``/mesh/nodes``, ``/modes/phi``, ``/modes/omega``).
    mode : int
        0-based mode index.
    output : path
        PNG to write.
    scale_fraction : float
        The largest displacement drawn, as a fraction of the body's size.

    Returns
    -------
    float
        The mode's frequency [Hz].
    """
    with h5py.File(model, "r") as f:
        nodes = f["mesh/nodes"][:]
        phi = f["modes/phi"][:, :, mode]
        freq = float(f["modes/omega"][mode]) / (2 * np.pi)
        unit = f.attrs.get("unit_length", "")
    size = float(np.ptp(nodes, axis=0).max())
    magnitude = np.linalg.norm(phi, axis=1)
    scale = scale_fraction * size / magnitude.max()
    deformed = nodes + scale * phi
    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    dot = max(0.8, 2000.0 / nodes.shape[0])  # coarse structural meshes: bigger dots
    ax.scatter(*nodes.T, s=0.4 * dot, color="0.8", alpha=0.3, depthshade=False)
    art = ax.scatter(*deformed.T, s=dot, c=magnitude, cmap="viridis", depthshade=False)
    lo, hi = np.minimum(nodes, deformed).min(axis=0), np.maximum(nodes, deformed).max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.set_xlabel(f"x (b1, spin axis) [{unit}]")
    ax.set_ylabel(f"y (b2) [{unit}]")
    ax.set_zlabel(f"z (b3) [{unit}]")
    ax.view_init(elev=22, azim=-58)
    fig.colorbar(art, ax=ax, shrink=0.6, label="|φ| (mass-normalized)")
    ax.set_title(f"mode {mode + 1}: {freq:.4g} Hz (displacement × {scale:.3g})", fontsize=10)
    fig.savefig(output, dpi=120)
    return freq


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--mixed",
        action="store_true",
        help="the shell/beam/mass model (meshes/antenna_mixed.toml): its default files "
        "and the figure prefix antenna_mixed",
    )
    parser.add_argument("--results", default=None, help="results.h5 of the spin-up scene")
    parser.add_argument("--model", default=None, help="the model file")
    parser.add_argument("--out", default=str(REPO / "docs/figures"))
    parser.add_argument("--modes", type=int, default=4, help="how many mode shapes to draw")
    args = parser.parse_args(argv)
    prefix = "antenna_mixed" if args.mixed else "antenna"
    label = "shell/beam/mass model" if args.mixed else "solid model"
    results = args.results or str(REPO / f"out/{prefix}_spinup/results.h5")
    model = args.model or str(REPO / f"out/{prefix}.h5")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = fig2(results, out / f"{prefix}_fig2.png", label=label)
    print(f"{prefix}_fig2.png: node {summary['node']} at {summary['position']}")
    for theory in ("present", "conventional"):
        if theory in summary:
            t, u = summary[theory]
            print(f"  {theory}: peak u2 = {u:.4g} at t = {t:.2f} s")
    for j in range(args.modes):
        freq = mode_figure(model, j, out / f"{prefix}_mode{j + 1}.png")
        print(f"{prefix}_mode{j + 1}.png: {freq:.4g} Hz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
