"""Output points snapped far from where they were asked for (issue 27 item 23).

A scene's output point is reported at its nearest node; the binding refuses a point
farther than 0.2 × the body's bounding-box diagonal (off the body).  Below that it
snapped silently — up to a fifth of the body away, so the results were those of another
place.  A point on the body lies within about one node spacing h of its nearest node (half
the diagonal of an element), so a distance beyond both h (the spacing at that node: the
distance to its nearest neighbour node) and :data:`SNAP_SHARE` of the diagonal means the
position is not on the body's surface or inside it where asked: warned per point.

A point whose node is a clamped node (every mode shape, φ and ψ, zero there) reports a
displacement that is zero by the boundary condition, whatever the run: a point asked for
at the tip of a beam built in millimetres with the position given in metres snaps onto the
clamp, 10 mm away, and printed 0 for the whole run.  Such points are warned too
(:func:`clamped_points`), naming the model's length unit, in which positions are given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .point_range import clamped_mask

__all__ = ["SNAP_SHARE", "ClampedPoints", "FarPoints", "clamped_points", "far_snapped_points"]

#: Distances up to this share of the body's bounding-box diagonal are never flagged.
SNAP_SHARE = 0.02


@dataclass(frozen=True)
class FarPoints:
    """The output points snapped beyond the allowance, worst first.

    Attributes
    ----------
    names : tuple of str
    distances, spacings, allowances : (k,) arrays [length]
    diagonal : float
        The nodes' bounding-box diagonal [length].
    """

    names: tuple[str, ...]
    distances: np.ndarray
    spacings: np.ndarray
    allowances: np.ndarray
    diagonal: float

    def message(self, length_unit: str = "") -> str:
        unit = f" {length_unit}" if length_unit else ""
        if not self.names:
            return (
                "every output point lies within its node spacing, or 2 % of the body's "
                "diagonal, of its node"
            )
        items = "; ".join(
            f"{n} {d:.4g}{unit} from its node ({d / self.diagonal:.1%} of the body's diagonal, "
            f"{d / h:.3g}× the node spacing {h:.3g}{unit} there)"
            for n, d, h in zip(self.names, self.distances, self.spacings, strict=True)
        )
        return (
            f"output point(s) snapped far from the requested position — {items}: their results "
            "are those of that node, not of the position asked for; give positions on the body "
            "(the run's output-point lines show the nodes), or refine the mesh there"
        )

    def values(self) -> dict[str, object]:
        return {
            "points": np.array(self.names, dtype=object),
            "distances": self.distances,
            "node_spacings": self.spacings,
            "allowances": self.allowances,
            "snap_share": SNAP_SHARE,
        }


def far_snapped_points(points, nodes: np.ndarray) -> FarPoints:
    """The points of ``points`` (:class:`flexbody.dynamics.scene.OutputPoint`) farther from
    their node than both the node spacing there and :data:`SNAP_SHARE` of the diagonal."""
    nodes = np.asarray(nodes, dtype=float)
    diagonal = float(np.linalg.norm(np.ptp(nodes, axis=0))) if nodes.size else 0.0
    far = []
    if len(points) and nodes.shape[0] > 1:
        for p in points:
            # the node's distance to its nearest other node (the second smallest of its
            # distances to all nodes, itself at 0 the smallest): O(n) a point, no tree
            gaps = np.sqrt(np.sum((nodes - nodes[p.node_index]) ** 2, axis=1))
            spacing = float(np.partition(gaps, 1)[1])
            allowance = max(spacing, SNAP_SHARE * diagonal)
            if p.distance > allowance:
                far.append((p.name, float(p.distance), spacing, allowance))
    far.sort(key=lambda item: -item[1] / item[3])
    names = tuple(item[0] for item in far)
    columns = [np.array([item[i] for item in far], dtype=float) for i in (1, 2, 3)]
    return FarPoints(names, *columns, diagonal)


@dataclass(frozen=True)
class ClampedPoints:
    """The output points whose node is a clamped node.

    Attributes
    ----------
    names : tuple of str
    nodes : (k,) int
        Their nodes (indices into the model's nodes).
    requested : (k, 3)
        The positions asked for [length].
    distances : (k,)
        From the requested position to the node [length].
    with_stress : (k,) bool
        The model holds stress shapes at the point's node: its stress is a result (the
        root stress of a cantilever is its largest), only its displacement is zero.
    """

    names: tuple[str, ...]
    nodes: np.ndarray
    requested: np.ndarray
    distances: np.ndarray
    with_stress: np.ndarray

    @property
    def warned(self) -> tuple[str, ...]:
        """The points on the clamp without stress shapes: nothing of theirs is a result."""
        return tuple(n for n, s in zip(self.names, self.with_stress, strict=True) if not s)

    def message(self, length_unit: str = "") -> str:
        """One line naming the points, why their displacement is zero, and the fix."""
        unit = f" {length_unit}" if length_unit else ""

        def item(i: int) -> str:
            r = ", ".join(f"{c:.4g}" for c in self.requested[i])
            return (
                f"{self.names[i]} (requested ({r}), snapped to node {self.nodes[i]}, "
                f"{self.distances[i]:.4g}{unit} away)"
            )

        warned = [i for i, s in enumerate(self.with_stress) if not s]
        stressed = [i for i, s in enumerate(self.with_stress) if s]
        parts = []
        if warned:
            where = f"the model's unit is{unit}" if unit else "the model's units"
            parts.append(
                f"output point(s) on the clamp — {'; '.join(item(i) for i in warned)}: every "
                "mode shape is zero at a clamped node, so their displacement is zero by the "
                "boundary condition, not a result of the run; give positions off the clamp, "
                f"and check the scene's length unit against the model's ({where}, in which "
                "the scene's positions are given)"
            )
        if stressed:
            parts.append(
                f"output point(s) on the clamp with stress shapes — "
                f"{'; '.join(item(i) for i in stressed)}: their displacement is zero by the "
                "boundary condition, their stress is a result"
            )
        return "; ".join(parts)


def clamped_points(
    points, phi: np.ndarray, psi: np.ndarray | None = None, stress_nodes=()
) -> ClampedPoints:
    """The points of ``points`` (:class:`flexbody.dynamics.scene.OutputPoint`) whose node is
    clamped (:func:`flexbody.dynamics.point_range.clamped_mask`: all of φ and ψ zero);
    ``stress_nodes``: the nodes where the model holds stress shapes."""
    clamped = clamped_mask(phi, psi)
    stressed = {int(k) for k in np.asarray(stress_nodes, dtype=int).reshape(-1)}
    if np.all(clamped):  # no mode moves any node: nothing to tell a clamp by
        on = []
    else:
        on = [p for p in points if clamped[int(p.node_index)]]
    return ClampedPoints(
        tuple(p.name for p in on),
        np.array([int(p.node_index) for p in on], dtype=int),
        np.array([np.asarray(p.requested_position, dtype=float) for p in on]).reshape(-1, 3),
        np.array([float(p.distance) for p in on], dtype=float),
        np.array([int(p.node_index) in stressed for p in on], dtype=bool),
    )
