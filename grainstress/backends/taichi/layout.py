"""Layout constants every Taichi model's spec is built from: the column tile of the fixed-order row
reductions, consecutive channel offsets, the depth slots of the observers, and the overload's terms.

Column tiles.  Row reductions are computed per *tile* of ``TILE`` columns and then merged in a fixed
order (realisation, then tile).  The tiling depends on the width only, so every kernel design performs
the same floating-point operations in the same order and gives the same bits, whatever the batch size
or thread count.
"""
from __future__ import annotations

import math

TILE = 1024  # columns per reduction tile (a multiple of 4, the widest Philox block)


def channels(*fields: tuple) -> tuple:
    """Consecutive channel offsets of ``(present, width)`` fields (-1 for an absent one), then the total."""
    offsets, c = [], 0
    for present, width in fields:
        offsets.append(c if present else -1)
        c += width if present else 0
    return (*offsets, c)


def mean_overload(plan) -> float:
    """The overload's mean per column (0 without one; a point load spread over the width)."""
    ov = plan.overload
    return 0.0 if ov[0] == "none" else ov[-1] / (plan.width if ov[0] == "point" else 1)


def overload_terms(ov: tuple) -> tuple:
    """``(B0, A0·sqrt(3), mean, point column, point magnitude)`` of ``plan.overload`` (neutral when absent)."""
    kind = ov[0]
    return (ov[1] if kind == "uniform" else 0.0,
            ov[1] * math.sqrt(3.0) if kind == "random" else 0.0,
            ov[2] if kind == "random" else 0.0,
            ov[1] if kind == "point" else -1,
            ov[2] if kind == "point" else 0.0)


def depth_slots(plan) -> dict:
    """The sorted unique depths of each observer kind (slot = index, the reference's row order)."""
    return dict(hist_slots=tuple(sorted(set(plan.hist_depths))),
                corr_slots=tuple(sorted(set(plan.corr_depths))),
                resp_slots=tuple(sorted(set(plan.response_depths))) if plan.response else (),
                pres_slots=tuple(sorted(set(plan.pressure_depths))))
