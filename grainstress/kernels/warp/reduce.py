"""Per-granule moments from per-thread partial sums, in a fixed order (deterministic).

The granule of realisations [32·i, 32·i + 32) of a batch (the last may be
short, see :mod:`grainstress.observables.granules`) is reduced by one thread,
realisation by realisation and strip by strip, always in the same order: no
float atomics, so the result is the same bits on every run.

* :data:`shifted`: site moments from shifted sums S1 = Σ(x - c), S2 = Σ(x - c)²
  over ``sites`` sites per realisation: mean = c + S1/n, M2 = S2 - S1²/n
  (exact algebra; the rounding of M2 is ~ n·eps·(1 + (mean - c)²/var), and c
  is the nominal mean <w>_d, exact for periodic sides);
* :data:`twopass4`: moments over realisations of v_b = Σ_strips X[t, a, b, s]
  (optionally v_b², for <[x]²>), two-pass like ``Moments.of``;
* :data:`twopass3`: moments over realisations of X[i, k, b] (response rows, a(x));
* :data:`fold`: per-strip sums -> per-realisation sums, FOLD strips per thread and
  pass (``ROWS`` scheme: a wide row has thousands of strips; summing them in
  passes keeps thousands of threads busy instead of one per granule).
"""

import warp as wp

from ...observables.moments import GRANULE

wp.set_module_options({"fuse_fp": False, "enable_backward": False})

F1 = wp.array(dtype=wp.float64)
F3 = wp.array3d(dtype=wp.float64)
F4 = wp.array4d(dtype=wp.float64)


@wp.kernel
def shifted(X: F4, a1: int, a2: int, shift: F1, t_off: int, sites: int, nb: int, mean: F3, m2: F3, col: int):
    gi, t = wp.tid()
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


@wp.func
def _total(X: F4, t: int, a: int, b: int, square: int):
    v = wp.float64(0.0)
    for s in range(X.shape[3]):
        v = v + X[t, a, b, s]
    if square != 0:
        v = v * v
    return v


@wp.kernel
def twopass4(X: F4, a: int, square: int, t_off: int, nb: int, mean: F3, m2: F3, col: int):
    gi, t = wp.tid()
    b0 = gi * GRANULE
    b1 = wp.min(nb, b0 + GRANULE)
    tot = wp.float64(0.0)
    for b in range(b0, b1):
        tot = tot + _total(X, t, a, b, square)
    mu = tot / wp.float64(b1 - b0)
    ss = wp.float64(0.0)
    for b in range(b0, b1):
        d = _total(X, t, a, b, square) - mu
        ss = ss + d * d
    mean[gi, t + t_off, col] = mu
    m2[gi, t + t_off, col] = ss


@wp.kernel
def twopass3(X: F3, nb: int, mean: F3, m2: F3):
    gi, i, k = wp.tid()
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
