"""The ``corr`` kernel of the q-model and tensorial modules: a(x) of one stored row.

a(x) = mean_i δw_i·δw_{i+x}, δw = w - <w>_d (circular lags with periodic sides, the W-x
pairs with open ones), for x = 0..max_lag, and mean_i δw_i in the last column:
cbuf[cd, x, b], shape (correlation depths, max_lag + 2, batch).
"""

import warp as wp


def corr_kernel(kernel, load, A, W: int, periodic: bool):
    """The ``corr(w, par, mu, cd, max_lag, cbuf, width)`` kernel of a module (``kernel``: its decorator).

    ``load(w, par, i, b)``: the stored value of column i (parity par) of realisation b, of the
    state array type ``A``; W the width, ``periodic`` the sides (closure constants).
    """
    F3 = wp.array3d(dtype=wp.float64)

    # (``width`` is W as a float64 argument: Warp 1.19 retypes a closure constant in place
    # when it is passed to wp.float64(), which would break the integer uses of W.)
    @kernel
    def corr(w: A, par: int, mu: wp.float64, cd: int, max_lag: int, cbuf: F3, width: wp.float64):
        b, x = wp.tid()
        a = wp.float64(0.0)
        if x <= max_lag:
            if wp.static(periodic):
                for i in range(W):
                    a = a + (wp.float64(load(w, par, i, b)) - mu) * (wp.float64(load(w, par, (i + x) % W, b)) - mu)
                a = a / width
            else:
                for i in range(W - x):
                    a = a + (wp.float64(load(w, par, i, b)) - mu) * (wp.float64(load(w, par, i + x, b)) - mu)
                a = a / wp.float64(W - x)
        else:
            for i in range(W):
                a = a + (wp.float64(load(w, par, i, b)) - mu)
            a = a / width
        cbuf[cd, x, b] = a

    return corr
