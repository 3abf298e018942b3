"""Per-granule moments from per-thread partial sums, in a fixed order (deterministic).

The granule of realisations [32·i, 32·i + 32) of a batch (the last may be
short, see :mod:`grainstress.observables.granules`) is reduced by one thread,
realisation by realisation and strip by strip, always in the same order: no
float atomics, so the result is the same bits on every run.

Thread layout: the granule index is the *last* (fastest-varying) launch
dimension, so the 32 threads of a GPU warp reduce 32 neighbouring granules of
the same row and slot, and each load instruction of the warp reads 32
addresses 256 bytes apart inside one 8 KiB span (the next three iterations
hit the same 32-byte sectors).  With the row index last (the layout before),
a warp's 32 loads were n_row·batch·8 bytes apart (4 MiB for the profile at
262144 realisations: a power of two, so every load of the warp fell on the
same cache set and memory channel).  The order of the sums is unchanged: the
same bits as before.

* :data:`shifted`: site moments from shifted sums S1 = Σ(x - c), S2 = Σ(x - c)²
  over ``sites`` sites per realisation: mean = c + S1/n, M2 = S2 - S1²/n
  (exact algebra; the rounding of M2 is ~ n·eps·(1 + (mean - c)²/var), and c
  is the nominal mean <w>_d, exact for periodic sides);
* :data:`twopass4x2`: two sets of moments over realisations of v_b = X[t, a, b, 0]
  (optionally v_b², for <[x]²>) of a row buffer folded to one strip, two-pass like
  ``Moments.of``, in one launch (the centroid and its square; the two outflow sides);
* :data:`twopass3`: moments over realisations of X[i, k, b] (response rows, a(x));
* :data:`fold`: per-strip sums -> per-realisation sums, FOLD strips per thread and
  pass (``ROWS`` scheme: a wide row has thousands of strips; summing them in
  passes keeps thousands of threads busy instead of one per granule).
"""

import warp as wp

from grainstress.observables.moments import GRANULE

# max_unroll = GRANULE: twopass4x2's loops over the granule (constant trip count GRANULE) unroll, so that its
# register vectors are indexed by constants (a loop would index them at run time: local memory)
wp.set_module_options({"fuse_fp": False, "enable_backward": False, "max_unroll": GRANULE})

F1 = wp.array(dtype=wp.float64)
F3 = wp.array3d(dtype=wp.float64)
F4 = wp.array4d(dtype=wp.float64)


@wp.kernel
def shifted(X: F4, a1: int, a2: int, shift: F1, t_off: int, sites: int, nb: int, mean: F3, m2: F3, col: int):
    """Launch dim (rows, granules): mean/m2[gi, t + t_off, col] of the sites of row t (slots a1: S1, a2: S2)."""
    t, gi = wp.tid()
    b0 = gi * GRANULE
    b1 = wp.min(nb, b0 + GRANULE)
    s1 = wp.float64(0.0)
    s2 = wp.float64(0.0)
    for b in range(b0, b1):
        for s in range(X.shape[3]):
            s1 = s1 + X[t, a1, b, s]
            s2 = s2 + X[t, a2, b, s]
    n = wp.float64((b1 - b0) * sites)
    mean[gi, t + t_off, col] = shift[t + t_off] + s1 / n
    m2[gi, t + t_off, col] = wp.max(s2 - s1 * s1 / n, wp.float64(0.0))


VG = wp.types.vector(length=GRANULE, dtype=wp.float64)


@wp.func
def _folded(X: F4, t: int, a: int, b: int, square: int):
    """X[t, a, b, 0] (squared if ``square``): realisation b's value of an X whose strips are folded to one."""
    v = X[t, a, b, 0]
    return wp.where(square != 0, v * v, v)


@wp.kernel
def twopass4x2(X: F4, a0: int, sq0: int, a1: int, sq1: int, t_off: int, nb: int,
               mean0: F3, m20: F3, col0: int, mean1: F3, m21: F3, col1: int):
    """Two two-pass reductions of a folded X (one strip: X.shape[3] == 1, as ``WarpHost._fold``
    leaves it) in one launch (launch dim (rows, granules)): slot a0 (squared if sq0)
    into mean0/m20[gi, t + t_off, col0] and slot a1 (sq1) into mean1/m21[..., col1].

    The granule's v_b are read once into registers (two vectors of GRANULE float64, every index a
    compile-time constant) instead of four times from memory; both passes then sum them realisation
    by realisation, the order of the single reduction (``twopass4``) it replaced, so the results are
    those bits.  Used for the centroid (a0 = a1, squared or not) and the outflow (left and right slots).
    """
    t, gi = wp.tid()
    b0 = gi * GRANULE
    n = wp.min(nb, b0 + GRANULE) - b0
    # no `if` below: Warp turns a vector assigned under a branch into a select of the whole vector, which
    # puts it in local memory (seen in the PTX); past a short granule's end, k reads the last realisation
    # again and wp.where keeps the sums as they are
    v0 = VG()
    v1 = VG()
    for k in range(wp.static(GRANULE)):
        bk = b0 + wp.min(k, n - 1)
        v0[k] = _folded(X, t, a0, bk, sq0)
        v1[k] = _folded(X, t, a1, bk, sq1)
    tot0 = wp.float64(0.0)
    tot1 = wp.float64(0.0)
    for k in range(wp.static(GRANULE)):
        tot0 = wp.where(k < n, tot0 + v0[k], tot0)
        tot1 = wp.where(k < n, tot1 + v1[k], tot1)
    mu0 = tot0 / wp.float64(n)
    mu1 = tot1 / wp.float64(n)
    ss0 = wp.float64(0.0)
    ss1 = wp.float64(0.0)
    for k in range(wp.static(GRANULE)):
        d0 = v0[k] - mu0
        d1 = v1[k] - mu1
        ss0 = wp.where(k < n, ss0 + d0 * d0, ss0)
        ss1 = wp.where(k < n, ss1 + d1 * d1, ss1)
    mean0[gi, t + t_off, col0] = mu0
    m20[gi, t + t_off, col0] = ss0
    mean1[gi, t + t_off, col1] = mu1
    m21[gi, t + t_off, col1] = ss1


@wp.kernel
def twopass3(X: F3, nb: int, mean: F3, m2: F3):
    """Launch dim (depths, columns, granules): mean/m2[gi, i, k] over the granule's X[i, k, b]."""
    i, k, gi = wp.tid()
    b0 = gi * GRANULE
    b1 = wp.min(nb, b0 + GRANULE)
    tot = wp.float64(0.0)
    for b in range(b0, b1):
        tot = tot + X[i, k, b]
    mu = tot / wp.float64(b1 - b0)
    ss = wp.float64(0.0)
    for b in range(b0, b1):
        d = X[i, k, b] - mu
        ss = ss + d * d
    mean[gi, i, k] = mu
    m2[gi, i, k] = ss


FOLD = 64   # strips summed per thread in one fold pass


@wp.kernel
def fold(X: F4, Y: F4):
    """Y[t, a, b, k] = Σ X[t, a, b, s] over the k-th group of FOLD strips (ROWS scheme)."""
    t, a, b, k = wp.tid()
    s0 = k * FOLD
    s1 = wp.min(X.shape[3], s0 + FOLD)
    v = wp.float64(0.0)
    for s in range(s0, s1):
        v = v + X[t, a, b, s]
    Y[t, a, b, k] = v
