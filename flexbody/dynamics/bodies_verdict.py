"""The verdict of a scene's placement of its ``[[bodies]]``: ``bodies_overlap``.

Apart from :mod:`flexbody.dynamics.bodies` (the placement and union of the bodies' models)
so that the placement never imports the verdicts' module
(:mod:`flexbody.dynamics.validity`, which the scene reader sits under): this module
imports both, and :func:`flexbody.dynamics.results.run_scene` and ``flexbody sweep`` call
:func:`placement_checks`.
"""

from __future__ import annotations

import math

import numpy as np

from .bodies import OVERLAP_CHECK, OVERLAP_FRACTION, BodyLayout
from .validity import STATUS_OK, STATUS_WARNING, Check

__all__ = ["overlap_check", "placement_checks"]


def overlap_check(layout: BodyLayout, length_unit: str = ""):
    """The ``bodies_overlap`` verdict of a scene of several bodies (theory ``"all"``).

    ``warning`` when two bodies come within :data:`OVERLAP_FRACTION` of the smaller
    one's size of each other (:attr:`BodyLayout.gaps`): each is simulated as if the
    other were not there, which no real pair of bodies can be; ``ok`` otherwise (the
    message then gives the closest pair).

    Parameters
    ----------
    layout : BodyLayout
        Of the united model (:func:`unite_models`).
    length_unit : str
        The model's length unit, for the message.

    Returns
    -------
    flexbody.dynamics.validity.Check
        Values: ``pairs`` (``"a,b"`` per pair of bodies), ``gaps`` and ``allowances``
        [length], ``fraction``.
    """
    unit = f" {length_unit}" if length_unit else ""
    gaps = layout.gaps
    values = {
        "pairs": np.array([f"{g.first},{g.second}" for g in gaps], dtype=object),
        "gaps": np.array([g.gap for g in gaps], dtype=float),
        "allowances": np.array([g.allowance for g in gaps], dtype=float),
        "fraction": OVERLAP_FRACTION,
    }
    share = f"{100 * OVERLAP_FRACTION:g} % of the smaller body's size"
    over = [g for g in gaps if g.overlapping]
    if over:
        pairs = "; ".join(
            f"bodies {g.first!r} and {g.second!r} overlap in space: nodes {g.gap:.4g}{unit} "
            f"apart away from their clamps, within {share} ({g.allowance:.4g}{unit})"
            for g in over
        )
        text = (
            f"{pairs}; each is simulated as if the other were not there; fix: give one of "
            "each pair another [[bodies]] position or axes"
        )
        return Check(OVERLAP_CHECK, "all", STATUS_WARNING, text, values)
    finite = [g for g in gaps if math.isfinite(g.gap)]
    if not finite:
        text = "no two bodies to overlap" if not gaps else "no nodes away from the clamps"
        return Check(OVERLAP_CHECK, "all", STATUS_OK, text, values)
    closest = min(finite, key=lambda g: g.gap / g.allowance)
    text = (
        f"no two bodies come within {share} of each other (closest: {closest.first!r} and "
        f"{closest.second!r}, nodes {closest.gap:.4g}{unit} apart, allowance "
        f"{closest.allowance:.4g}{unit}; node to node, away from the clamps)"
    )
    return Check(OVERLAP_CHECK, "all", STATUS_OK, text, values)


def placement_checks(scene) -> list:
    """The verdicts of a bound scene's placement of its bodies: :func:`overlap_check`.

    Parameters
    ----------
    scene : flexbody.dynamics.scene.Scene
        Bound (:func:`~flexbody.dynamics.scene.bind_scene`).

    Returns
    -------
    list of flexbody.dynamics.validity.Check
        Empty for a scene of one body (no ``[[bodies]]``).
    """
    layout = getattr(scene, "bodies", None)
    if layout is None:
        return []
    return [overlap_check(layout, scene.model.units.length)]
