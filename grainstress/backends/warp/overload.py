"""The overload of the top row (row 0, depth 1), shared by the q-model and tensorial ``top`` kernels.

Kinds (``spec.overload``; the numbers travel in the Params struct, see ``make_params``):
``none``; ``uniform``: + B0 on every column; ``random``: + mean + A0·√3·(2u - 1), u the
STREAM_OVERLOAD uniform of the column; ``point``: + magnitude on column ``prm.ov_col``.
"""

import warp as wp


def overload_adder(kind: str, real, Params, WM, u):
    """``wv = add(wv, j, m, sl, prm)``: the top weight ``wv`` of column j plus the overload ``kind``.

    m: the Philox words of the column's block (``WM``; read only for ``random``), sl the column
    in the block, ``u(m, 0, sl)`` its uniform (the backend's own, :func:`.philox.uniform` or
    :func:`.tensorial_site.uniform`).  ``kind`` is a closure constant: only its branch is compiled.
    """

    @wp.func
    def add(wv: real, j: int, m: WM, sl: int, prm: Params):
        v = wv
        if wp.static(kind == "uniform"):
            v = v + prm.ov_add
        if wp.static(kind == "random"):
            v = v + (prm.ov_add + prm.ov_amp * (real(2.0) * u(m, 0, sl) - real(1.0)))
        if wp.static(kind == "point"):
            if j == prm.ov_col:
                v = v + prm.ov_add
        return v

    return add
