"""From Philox words to uniform floats on (0, 1), the same way on every backend.

* float32: one word per draw, u = (m + 1/2)·2^-23 with m = word >> 9
  (23 bits; with the half-offset that is 24 significant bits, all a float32
  holds, and u lies in [2^-24, 1 - 2^-24], never 0 or 1).
* float64: two words per draw (hi, lo), u = (m + 1/2)·2^-52 with
  m = (hi >> 12)·2^32 + lo (52 bits; u in [2^-53, 1 - 2^-53]).

Because u is never 0, ``log(u)`` is always finite.

Word allocation (shared by all backends, see ``DRAWS_PER_CALL``): for draw
index d of the grain at (row t, column i), the Philox counter is
(i // K, t, d, stream) with K = 4 columns per call in float32 and K = 2 in
float64; column i uses word i % 4 (float32) or words 2(i % 2), 2(i % 2)+1
(float64).  One Philox call thus serves K neighbouring grains.

2+1-D layers (rows of W × W grains, :mod:`grainstress.formulae.lattice3d`): the grain at
(row t, x index i, y index j) with draw index d uses the counter
(i // K, t, d + 2^8·j, stream) (:func:`layer_draw`), the same words of the call as above.  The
y index lives in the upper 24 bits of the draw word, so a layer's line j = 0 draws exactly what a
2D row draws, different lines never share a counter while d < 2^8 and j < 2^24, and one call
still serves K neighbouring grains of a line (along x).

Free names: ``u32``, ``u64``, ``real`` (the float type of the precision).
"""

TWO_M23 = 1.1920928955078125e-07   # 2**-23, exact in float32
TWO_M52 = 2.220446049250313e-16    # 2**-52, exact in float64

COLUMNS_PER_CALL = {"float32": 4, "float64": 2}
DRAW_BITS = 8                      # draw indices of one grain: d < 2^8 (the y index above them)
MAX_LAYER_LINES = 1 << 24          # y indices of a 2+1-D layer: j < 2^24


def u01_f32(word):
    """Uniform on (0, 1) in float32 from one 32-bit word."""
    return (real(word >> u32(9)) + real(0.5)) * real(TWO_M23)


def u01_f64(hi, lo):
    """Uniform on (0, 1) in float64 from two 32-bit words."""
    m = (u64(hi >> u32(12)) << u64(32)) | u64(lo)
    return (real(m) + real(0.5)) * real(TWO_M52)


def layer_draw(d, j):
    """The draw word of draw index d for the grains of line j of a 2+1-D layer: d + 2^8·j."""
    return u32(d) | (u32(j) << u32(DRAW_BITS))
