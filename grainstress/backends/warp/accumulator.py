"""The per-thread accumulator of the site observers, shared by the q-model (:mod:`.site`) and the
tensorial models (:mod:`.tensorial_site`): its type, the sums the observers add to it, and the
writer of one row's sums.

The accumulator is a float64 vector whose slots are the spec's (:mod:`.specs`); every slot
index below is a closure constant, so each access compiles to a fixed register.
"""

from functools import lru_cache

import warp as wp

from grainstress.observables.moments import GRANULE


def acc_type(spec):
    return wp.types.vector(length=spec.slots["n"], dtype=wp.float64)


def pair_adder(AV, i1: int, i2: int):
    """``acc = add(acc, d)``: acc[i1] += d, acc[i2] += d² (the shifted sums S1, S2 of a site moment)."""

    @wp.func
    def add(acc: AV, d: wp.float64):
        acc[i1] = acc[i1] + d
        acc[i2] = acc[i2] + d * d
        return acc

    return add


def hist_counter(AV, hist_bin, i1: int, i2: int):
    """``acc = count(acc, w64, mu, b, hd, bpu, bins, counts)`` at a histogram depth hd >= 0: the bin of
    u = w/<w>_d counted in counts[granule, hd, bin + 1] (an integer atomic: exact and order-free), and the
    shifted sums of u - 1 in slots i1, i2.  ``hist_bin``: the backend's bound ``observe.hist_bin``."""
    add = pair_adder(AV, i1, i2)

    @wp.func
    def count(acc: AV, w64: wp.float64, mu: wp.float64, b: int, hd: int, bpu: wp.float64, bins: int,
              counts: wp.array3d(dtype=wp.int64)):
        u = w64 / mu
        k = hist_bin(u, bpu, bins)
        wp.atomic_add(counts, b // GRANULE, hd, k + 1, wp.int64(1))
        return add(acc, u - wp.float64(1.0))

    return count


def field_keeper(real, response: bool):
    """``keep(fields, b, nf, t, j, w64, g)``: the full fields (w, and g with a response) of site (t, j)
    of the batch's first nf realisations, fields[b, channel, t, j]."""

    @wp.func
    def keep(fields: wp.array4d(dtype=wp.float64), b: int, nf: int, t: int, j: int, w64: wp.float64, g: real):
        if b < nf:
            fields[b, 0, t, j] = w64
            if wp.static(response):
                fields[b, 1, t, j] = wp.float64(g)

    return keep


@lru_cache(maxsize=None)
def row_writer(spec):
    """``write(acc, rows, tl, b, s, hub, hd)``: store one row's per-thread sums.

    rows: (chunk rows, row slots, batch, strips); hub: (histogram depths, histogram slots, batch,
    strips), written at histogram depths (hd >= 0) only.
    """
    AV = acc_type(spec)
    sl = spec.slots
    n_row, HS, n_hist = sl["n_row"], sl.get(spec.HIST_SLOTS[0], 0), len(spec.HIST_SLOTS)

    @wp.func
    def write(acc: AV, rows: wp.array4d(dtype=wp.float64), tl: int, b: int, s: int,
              hub: wp.array4d(dtype=wp.float64), hd: int):
        for a in range(wp.static(n_row)):
            rows[tl, a, b, s] = acc[a]
        if wp.static(spec.hist):
            if hd >= 0:
                for a in range(wp.static(n_hist)):
                    hub[hd, a, b, s] = acc[HS + a]

    return write
