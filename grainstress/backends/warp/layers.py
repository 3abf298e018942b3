"""Reductions of 2+1-D layers on Warp, shared by the 2+1-D models: radial means of the response rows
and the lag sums of the connected correlation (host side: :mod:`grainstress.observables.layer_summaries`).

* :data:`radial`: ``out[rd, k, b]`` = the mean of ``rbuf[rd, site, b]`` over the grains of annulus k
  of that response depth, from a CSR list (``sites[rd, off[rd, k]:off[rd, k + 1]]``, increasing site
  index, as the NumPy reference sums them: :func:`grainstress.observables.radial.radial_mean`);
* :func:`lag_kernel`: ``out[cd, n, b, j]`` = Σ_i δw(i, j)·δw(i + Δi_n, j + Δj_n) over the pairs of line
  j (circular with periodic sides, inside the layer with open ones), and in the last lag slot
  Σ_i δw(i, j); folded over the lines by the host in a fixed order.

Every sum runs in a fixed order (no float atomics): the same bits on every run.
"""

import warp as wp

wp.set_module_options({"fuse_fp": False, "enable_backward": False})

F3 = wp.array3d(dtype=wp.float64)
I2 = wp.array2d(dtype=wp.int32)


@wp.kernel
def radial(rbuf: F3, sites: I2, off: I2, out: F3):
    """Launch dim (response depths, radii, batch): the annulus means of the stored response rows."""
    rd, k, b = wp.tid()
    a = off[rd, k]
    e = off[rd, k + 1]
    tot = wp.float64(0.0)
    for n in range(a, e):
        tot = tot + rbuf[rd, sites[rd, n], b]
    out[rd, k, b] = tot / wp.float64(e - a)


def lag_kernel(kernel, load, A, W: int, periodic: bool):
    """The ``lags(w, mu, di, dj, nlag, cd, out)`` kernel of a module (``kernel``: its decorator), launch dim
    (batch, lags + 1, W lines).  ``load(w, b, i, j)``: grain (i, j) of realisation b in the state ``w``
    (array type ``A``); W, ``periodic``: closure constants."""
    I1 = wp.array(dtype=wp.int32)
    F4 = wp.array4d(dtype=wp.float64)

    @kernel
    def lags(w: A, mu: wp.float64, di: I1, dj: I1, nlag: int, cd: int, out: F4):
        b, n, j = wp.tid()
        a = wp.float64(0.0)
        if n < nlag:
            dx = di[n]
            dy = dj[n]
            j2 = j + dy
            if wp.static(periodic):
                j2 = ((j2 % W) + W) % W
                for i in range(W):
                    i2 = ((i + dx) % W + W) % W
                    a = a + (wp.float64(load(w, b, i, j)) - mu) * (wp.float64(load(w, b, i2, j2)) - mu)
            else:
                if j2 >= 0 and j2 < W:
                    for i in range(wp.max(0, -dx), wp.min(W, W - dx)):
                        a = a + (wp.float64(load(w, b, i, j)) - mu) * (wp.float64(load(w, b, i + dx, j2)) - mu)
        else:
            for i in range(W):
                a = a + (wp.float64(load(w, b, i, j)) - mu)
        out[cd, n, b, j] = a

    return lags
