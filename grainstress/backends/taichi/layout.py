"""Layout constants every Taichi model's spec is built from: the column tile of the fixed-order row
reductions, consecutive channel offsets, and the depth slots of the observers.

Column tiles.  Row reductions are computed per *tile* of ``TILE`` columns and then merged in a fixed
order (realisation, then tile).  The tiling depends on the width only, so every kernel design performs
the same floating-point operations in the same order and gives the same bits, whatever the batch size
or thread count.
"""
from __future__ import annotations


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
    return plan.overload.mean_per_column(plan.width)


def depth_slots(plan) -> dict:
    """The sorted unique depths of each observer kind (slot = index, the reference's row order)."""
    return dict(hist_slots=tuple(sorted(set(plan.hist_depths))),
                corr_slots=tuple(sorted(set(plan.corr_depths))),
                resp_slots=tuple(sorted(set(plan.response_depths))) if plan.response else (),
                pres_slots=tuple(sorted(set(plan.pressure_depths))))
