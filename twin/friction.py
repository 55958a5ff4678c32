"""Cable–disc friction: capstan sizing of the dry friction a cable meets in its disc holes.

A cable bent by the wrap angle η_j over its holes needs F_j·e^{μη_j} on one side to slide
against F_j on the other (capstan law), so its sliding is resisted by

    f_j = F_j (e^{μ η_j} − 1)                                            (eq 24–25)

opposing the sliding (paper-notes discrepancy 7). With an inextensible rope the cable slides
through the holes exactly as fast as its free end moves, so the twin applies f_j as the
``frictionloss`` (dry friction) of hanger j's slide, re-sized every step from the current
tension and route.
"""

from __future__ import annotations

import numpy as np

__all__ = ["wrap_angles", "capstan_friction"]


def wrap_angles(paths: np.ndarray) -> np.ndarray:
    """η (C,) rad: total turning angle of polylines ``paths`` (C, M, 3) at their interior points.

    For a cable path hook → base hole → disc holes → anchor this is the angle it wraps
    over the base hole (entering from the hanging rope) and every intermediate disc.
    """
    seg = np.diff(np.asarray(paths, dtype=float), axis=1)                       # (C, M−1, 3)
    seg /= np.linalg.norm(seg, axis=2, keepdims=True)
    cos = np.clip(np.sum(seg[:, 1:] * seg[:, :-1], axis=2), -1.0, 1.0)
    return np.sum(np.arccos(cos), axis=1)


def capstan_friction(tensions, wrap, mu: float) -> np.ndarray:
    """f = F (e^{μη} − 1), (C,) N, for tensions F (C,) N ≥ 0 (negatives count as 0) and η (C,) rad."""
    f = np.maximum(np.asarray(tensions, dtype=float), 0.0)
    return f * np.expm1(mu * np.asarray(wrap, dtype=float))
