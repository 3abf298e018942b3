"""Formulae of the tensorial observables, shared by every backend.

* Peaks of the response (estimates of c_R and of the diffusive width): each
  half of the lattice, x > 0 (``side`` = +1) and x < 0 (``side`` = -1), is
  weighted by :func:`half_weight`; the source column x = 0 counts one half
  in each, so a symmetric response splits evenly.
* σxz histogram: v = σxz/<σzz>_d is binned on [-u_max, u_max) by shifting it
  into [0, 2u_max) (:func:`sxz_bin`, with ``observe.hist_bin``'s conventions:
  -1 below, ``bins`` at or above).

Free names: ``real``, ``floor_int``, ``minimum``, ``select``.
"""


def half_weight(x, side):
    """Weight of a site at x in the half ``side`` (±1): 1 inside, ½ on x = 0, 0 outside."""
    return select(x * real(side) > real(0.0), real(1.0), select(x == real(0.0), real(0.5), real(0.0)))


def sxz_bin(v, u_max, bins_per_unit, bins):
    """Bin of v on [-u_max, u_max): -1 below, ``bins`` at or above."""
    s = v + u_max
    b = floor_int(s * bins_per_unit)
    return select(s < real(0.0), -1, minimum(b, bins))
