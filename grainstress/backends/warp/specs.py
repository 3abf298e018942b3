"""What the q-model's :class:`.spec.Spec` and the tensorial :class:`.tensorial_spec.TSpec` share:
Philox columns per call, the strip count and the per-thread accumulator slot table.

Slots of the accumulator vector (float64), in order: the *row* slots (stored per row of
a chunk) of each observer the spec has, in ``ROW_SLOTS`` order, then ``HIST_SLOTS``
(stored per histogram depth).  ``slots["n_row"]`` counts the row slots, ``slots["n"]``
all of them (at least 1: Warp has no empty vector).
"""

from grainstress.formulae.uniform import COLUMNS_PER_CALL


class SpecBase:
    """Properties of a frozen spec dataclass with fields ``precision``, ``width``, ``strip``, ``hist``
    and the observer flags named in ``ROW_SLOTS`` (class attributes, not fields: the spec's repr,
    hash and cache keys are its fields alone)."""

    ROW_SLOTS = ()      # (observer flag, its slot names), in slot order
    HIST_SLOTS = ()     # slot names of the histogram sums

    @property
    def K(self) -> int:
        """Columns served by one Philox call."""
        return COLUMNS_PER_CALL[self.precision]

    @property
    def nstrips(self) -> int:
        return -(-self.width // self.strip)

    @property
    def slots(self) -> dict[str, int]:
        names = [n for flag, group in self.ROW_SLOTS if getattr(self, flag) for n in group]
        n_row = len(names)
        if self.hist:
            names += list(self.HIST_SLOTS)
        out = {n: i for i, n in enumerate(names)}
        out["n_row"] = n_row
        out["n"] = max(1, len(names))
        return out
