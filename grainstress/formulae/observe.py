"""Formulae of the observables, shared by every backend.

Free names: ``real``, ``floor_int``, ``minimum``, ``select``.
"""


def hist_bin(u, bins_per_unit, bins):
    """Bin of u = w/<w> on [0, u_max): -1 below 0, ``bins`` at or above u_max."""
    b = floor_int(u * bins_per_unit)
    return select(u < real(0.0), -1, minimum(b, bins))


def centred_x(i, shift, source, width, periodic):
    """x of column i relative to the source column, in column spacings.

    ``shift`` is the row's stagger (:func:`lattice.row_shift`); with periodic
    sides x is wrapped into [-width/2, width/2).
    """
    x = real(i) + shift - real(source)
    half = real(0.5) * real(width)
    wrap = real(width) * real(periodic)
    return select(x >= half, x - wrap, select(x < -half, x + wrap, x))
