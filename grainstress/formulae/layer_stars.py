"""The in-layer neighbour stars of 2+1-D layers stacked simply (each grain right above one below).

The 2+1-D tensorial model (``grainstress/models/tensorial3d``) gives every grain a vertical leg to
the grain right below it and n inclined legs to that grain's n nearest neighbours in the layer
below: the lattice is simple cubic (square layers, n = 4) or simple hexagonal (triangular layers,
n = 6), so rows have no shift (unlike the close-packed stackings of :mod:`.lattice3d`, where a
grain rests in a hollow of the layer below).

Layers use the axial indexing of :mod:`.lattice3d`: grain (i, j), stored [j][i], sits at the
horizontal position (i + c·j, s·j) with (c, s) = (0, 1) (square) or (1/2, √3/2) (triangular), in
in-layer spacings a.  Leg k reaches the grain (i + di_k, j + dj_k) of the next row, at the unit
horizontal vector e_k = (ex_k, ey_k):

* ``square``: k = 0..3 along +x, -x, +y, -y;
* ``triangular``: k = 0..5 at the angles kπ/3 (axial offsets (1, 0), (0, 1), (-1, 1), (-1, 0),
  (0, -1), (1, -1)).

Both stars are symmetric (e_k and -e_k both present) and isotropic to second order,
Σ_k e_k e_kᵀ = (n/2)·I, which is what makes the emission rule's stress σxx = σyy, σxy = 0; only
the triangular star is isotropic to fourth order, Σ_k (e_k·θ̂)⁴ = 3n/8 for every direction θ̂
(the square one's is n(cos⁴θ + sin⁴θ)/2), which sets the lattice's own diffusion and its
stability bound (:mod:`grainstress.models.tensorial3d.stability`).

Plain data (no free names): every backend reads these tables on the host and unrolls the legs.

>>> [STARS["square"].offsets[k] for k in range(4)]
[(1, 0), (-1, 0), (0, 1), (0, -1)]
>>> [round(sum(e[0] * e[0] for e in s.vectors), 12) for s in STARS.values()]
[2.0, 3.0]
"""
from __future__ import annotations

import math
from dataclasses import dataclass

SQRT3_2 = 0.8660254037844386   # √3/2 (:data:`grainstress.formulae.lattice3d.SQRT3_2`)


@dataclass(frozen=True)
class Star:
    """The n inclined legs of a grain: axial offsets (di, dj) and unit horizontal vectors (ex, ey)."""

    name: str
    offsets: tuple[tuple[int, int], ...]
    vectors: tuple[tuple[float, float], ...]
    metric: tuple[float, float]         # (c, s): grain (i, j) at horizontal (i + c·j, s·j)
    min_quartic: float                  # min over directions θ̂ of (1/n)·Σ_k (e_k·θ̂)⁴

    @property
    def n(self) -> int:
        return len(self.offsets)

    def quartic(self, theta: float) -> float:
        """(1/n)·Σ_k (e_k·θ̂)⁴ in the direction at angle ``theta``: 3/8 (triangular), (cos⁴θ + sin⁴θ)/2
        (square, least on the diagonals: :attr:`min_quartic` = 1/4)."""
        c, s = math.cos(theta), math.sin(theta)
        return sum((ex * c + ey * s) ** 4 for ex, ey in self.vectors) / self.n

    def position(self, i, j):
        """Horizontal position (x, y) of axial (i, j) (floats or arrays)."""
        c, s = self.metric
        return i + c * j, s * j


def _triangular() -> Star:
    offsets = ((1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1))
    vectors = tuple((o[0] + 0.5 * o[1], SQRT3_2 * o[1]) for o in offsets)
    return Star("triangular", offsets, vectors, (0.5, SQRT3_2), 0.375)


STARS: dict[str, Star] = {
    "square": Star("square", ((1, 0), (-1, 0), (0, 1), (0, -1)),
                   ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)), (0.0, 1.0), 0.25),
    "triangular": _triangular(),
}
"""``model.lattice`` -> its :class:`Star`."""
