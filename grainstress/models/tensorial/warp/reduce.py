"""Per-granule reductions specific to the tensorial observables (fixed order, one thread per granule).

As :mod:`.reduce` (whose ``shifted``, ``twopass3``, ``twopass4x2`` and ``fold`` serve the
other observables): two-pass moments over the realisations of each granule, no float
atomics, so the same bits on every run.
"""

import warp as wp

from grainstress.observables.moments import GRANULE


F3 = wp.array3d(dtype=wp.float64)
wp.set_module_options({"fuse_fp": False, "enable_backward": False})


@wp.func
def peak_value(P: F3, t: int, a: int, b: int):
    """Quantity a of realisation b: the six peak sums (a < 6), or X_+ - X_- (a = 6: P[.,4] - P[.,1])."""
    v = wp.float64(0.0)
    if a < 6:
        v = P[t, a, b]
    else:
        v = P[t, 4, b] - P[t, 1, b]
    return v


@wp.kernel
def peaks(P: F3, t_off: int, nb: int, pm: F3, pm2: F3, px: F3, px2: F3, pv: F3, pv2: F3,
          ps: F3, ps2: F3):
    """Granule moments of (m_h, X_h, V_h) per half and of X_+ - X_- (``TensorObservers._peaks``),
    two-pass over the realisations of each granule; P: (rows, 6, batch) from ``peak_row``.  Launch dim
    (rows, granules): the granule index varies fastest, so a warp's loads are 256 B apart (see :mod:`.reduce`)."""
    t, gi = wp.tid()
    b0 = gi * GRANULE
    b1 = wp.min(nb, b0 + GRANULE)
    n = wp.float64(b1 - b0)
    tt = t + t_off
    for a in range(7):
        tot = wp.float64(0.0)
        for b in range(b0, b1):
            tot = tot + peak_value(P, t, a, b)
        mu = tot / n
        ss = wp.float64(0.0)
        for b in range(b0, b1):
            d = peak_value(P, t, a, b) - mu
            ss = ss + d * d
        h = a // 3
        if a == 6:
            ps[gi, tt, 0] = mu
            ps2[gi, tt, 0] = ss
        elif a % 3 == 0:
            pm[gi, tt, h] = mu
            pm2[gi, tt, h] = ss
        elif a % 3 == 1:
            px[gi, tt, h] = mu
            px2[gi, tt, h] = ss
        else:
            pv[gi, tt, h] = mu
            pv2[gi, tt, h] = ss


@wp.kernel
def fractions(C: wp.array3d(dtype=wp.int32), nb: int, width: wp.float64, mean: F3, m2: F3):
    """Granule moments over realisations of the per-realisation bin fractions count/W (``hist_sxz``).
    Launch dim (depths, bins + 2, granules), the granule index fastest (see :mod:`.reduce`)."""
    i, k, gi = wp.tid()
    b0 = gi * GRANULE
    b1 = wp.min(nb, b0 + GRANULE)
    tot = wp.float64(0.0)
    for b in range(b0, b1):
        tot = tot + wp.float64(C[i, k, b]) / width
    mu = tot / wp.float64(b1 - b0)
    ss = wp.float64(0.0)
    for b in range(b0, b1):
        d = wp.float64(C[i, k, b]) / width - mu
        ss = ss + d * d
    mean[gi, i, k] = mu
    m2[gi, i, k] = ss
