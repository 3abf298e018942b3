"""Geometry of the 2+1-D lattices: layers of W × W grains stacked in depth, in in-layer spacings.

A row (depth t, one unit per row) is a layer of grains indexed (i, j) = (x index, y index),
stored [y][x].  Leg k of a grain of row t reaches grain (i + dx_k(t), j + dy_k(t)) of row t+1;
the axial position of grain (i, j) of row t is (i + s_t, j + s_t) with the row shift s_t below,
and its physical horizontal position is (a + c·b, s·b) for axial (a, b), with (c, s) = (0, 1) on
the square lattice and (1/2, √3/2) on the triangular one (neighbours in a layer are 1 apart).

* ``square`` (code 0), N = 4 legs: square layers, each grain resting on the 2 × 2 grains below
  (a body-centred stacking: layers shifted by (1/2, 1/2) on odd rows).  dx_k = k % 2 - 1 + t % 2,
  dy_k = k // 2 - 1 + t % 2 (the 2D staggered N = 2 offsets of :mod:`.lattice` on each axis);
  s_t = (t % 2)/2; each leg moves the grain by (±1/2, ±1/2).
* ``triangular`` (code 1), N = 3 legs: triangular layers in the ABC stacking of the face-centred
  cubic packing, each grain resting in the hollow of 3 grains below.  Axial offsets
  (0, 0), (-1, 0), (0, -1) while t % 3 < 2, and those + (1, 1) when t % 3 = 2 (the stacking
  returns to A after three layers); s_t = (t % 3)/3; each leg moves the grain by 1/√3 towards
  one of three directions 120° apart.

With q_k = 1/N every leg is equally likely and the mean step is zero on both lattices; the
variance of one step per horizontal axis is :func:`step_variance_layers` (1/4 square, 1/6
triangular).

>>> import numpy as np
>>> from grainstress.formulae import bind, lattice3d
>>> L = bind.bind_modules([lattice3d], {"select": np.where, "real": np.float64})
>>> [(int(L.leg_offset_x(k, SQUARE, 0)), int(L.leg_offset_y(k, SQUARE, 0))) for k in range(4)]
[(-1, -1), (0, -1), (-1, 0), (0, 0)]
>>> [(int(L.leg_offset_x(k, TRIANGULAR, 2)), int(L.leg_offset_y(k, TRIANGULAR, 2))) for k in range(3)]
[(1, 1), (0, 1), (1, 0)]

Free names: ``real``, ``select`` (these are formulae, bound per backend like :mod:`.lattice`).
"""

SQUARE = 0
TRIANGULAR = 1
SQRT3_2 = 0.8660254037844386   # √3/2, the y spacing of the rows of a triangular layer

LATTICE_CODES = {"square": SQUARE, "triangular": TRIANGULAR}
"""Scene name (``model.lattice``) -> lattice code of the formulae."""
LATTICE_LEGS = {"square": 4, "triangular": 3}
"""Scene name -> N, the downward legs of every grain."""
ROW_PERIOD = {"square": 2, "triangular": 3}
"""Scene name -> the period in t of the leg offsets and row shifts (the kernels' row classes)."""


def leg_offset_x(k, lattice, t):
    """x offset of leg k from a parent in row t (0-based), in grains."""
    square = k % 2 - 1 + t % 2
    tri = select(k == 1, -1, 0) + select(t % 3 == 2, 1, 0)
    return select(lattice == SQUARE, square, tri)


def leg_offset_y(k, lattice, t):
    """y offset of leg k from a parent in row t (0-based), in grains."""
    square = k // 2 - 1 + t % 2
    tri = select(k == 2, -1, 0) + select(t % 3 == 2, 1, 0)
    return select(lattice == SQUARE, square, tri)


def layer_shift(lattice, t):
    """s_t: the axial shift of row t, the same on both axes (grain (i, j) sits at (i + s_t, j + s_t))."""
    return select(lattice == SQUARE, real(0.5) * real(t % 2), real(t % 3) / real(3.0))


def physical_x(a, b, lattice):
    """Horizontal x of the axial position (a, b): a on the square lattice, a + b/2 on the triangular."""
    return a + select(lattice == SQUARE, real(0.0), real(0.5)) * b


def physical_y(a, b, lattice):
    """Horizontal y of the axial position (a, b): b on the square lattice, b·√3/2 on the triangular."""
    return select(lattice == SQUARE, real(1.0), real(SQRT3_2)) * b


def step_variance_layers(lattice):
    """Variance per horizontal axis of one leg displacement at q = 1/N: 1/4 (square), 1/6 (triangular)."""
    return select(lattice == SQUARE, real(0.25), real(1.0) / real(6.0))
