"""Section 2.5 effects of the Warp q-model kernels: sandpile body, Edwards' bias, reflecting walls.

Each factory is specialised on a :class:`~.spec.Spec` and is called only when
the spec has the effect (``Spec.pile``, ``Spec.bias``, ``Spec.reflect``), so a
plain scene compiles none of it.  The arithmetic is :mod:`grainstress.formulae.pile`,
bound here to Warp (geometry in float64, the bias in the state precision), in the
order of the NumPy reference (``models/q/numpy.py``):

* :func:`body` — w_g inside the pile |x| <= c·(t + cap), 0 outside (eq. ``eps``);
* :func:`biased` — q_0 = (1 - v)/2, v = V0·sign(x) (+ noise·(2u - 1), draw 0 of
  stream 0) for the parent at x (eq. ``epe``, N = 2);
* :func:`walls` — a child of the ring gathers its legs in increasing k and, at a
  reflecting wall, adds after leg k the amounts of leg k that would leave
  (summed in increasing parent column): for the child W-1 and offset(k) > 0 the
  parents W-offset(k)..W-1, at ring slots k-1..k-offset(k); for child 0 and
  offset(k) < 0 the parents 0..-offset(k)-1, at ring slots -offset(0)..k+1
  (ring slot m holds the parent P - m, P = j - offset(0), see :mod:`.strip`).

The effect's numbers (c, cap, x_c, V0, noise) are compile-time constants of the
spec: scenes with other numbers compile their own module.
"""

import typing
from functools import lru_cache

import warp as wp

from grainstress.formulae import pile
from grainstress.formulae.bind import bind_modules
from grainstress.backends.warp import philox
from grainstress.backends.warp.prims import F, REAL, _wrapper, namespace


def _bind(precision: str):
    return bind_modules([pile], {**namespace(precision), "absolute": wp.abs},
                        wrap=_wrapper(precision), annotate=typing.Any)


P = {p: _bind(p) for p in REAL}
"""``P[precision]``: the :mod:`grainstress.formulae.pile` formulae as ``wp.func``."""
G = P["float64"]


@lru_cache(maxsize=None)
def body(spec):
    """``wv = body(j, xs, t, wg)``: the grain weight of column j of row t (row shift xs)."""
    real = REAL[spec.precision]
    c, cap, centre = spec.pile
    C, XC, CAP = wp.float64(c), wp.float64(centre), int(cap)
    Pp = P[spec.precision]

    @wp.func
    def body_of(j: int, xs: wp.float64, t: int, wg: real):
        return Pp.pile_body(G.inside_pile(G.pile_x(j, xs, XC), C, t, CAP), wg)

    return body_of


@lru_cache(maxsize=None)
def biased(spec):
    """``q = biased(m, s, p, xs)``: the fractions (q_0,) of parent p of a row with shift xs."""
    real, D = REAL[spec.precision], spec.draws
    v0, noise, centre = spec.bias
    V0, NOISE, XC = real(v0), real(noise), wp.float64(centre)
    Pp = P[spec.precision]
    QV = wp.types.vector(length=1, dtype=real)
    WM = philox.words_type(D)
    u = philox.uniform(spec.precision, D)

    @wp.func
    def q_bias(m: WM, s: int, p: int, xs: wp.float64):
        v = Pp.bias_drift(V0, real(G.sign(G.pile_x(p, xs, XC))))
        if wp.static(noise > 0.0):
            v = Pp.bias_noisy(v, NOISE, u(m, 0, s))
        q = QV()
        q[0] = Pp.bias_fraction(v)
        return q

    return q_bias


@lru_cache(maxsize=None)
def walls(spec, RM):
    """``v = gather(R, body, j, t)``: child j of row t+1 from the ring R, with reflecting walls."""
    real, N, W = REAL[spec.precision], spec.legs, spec.width
    Fp, Pp = F[spec.precision], P[spec.precision]

    @wp.func
    def gather(R: RM, body: real, j: int, t: int):
        off0 = Fp.leg_offset(0, N, t)
        v = body
        for k in range(wp.static(N)):
            v = v + R[k, k]
            off = Fp.leg_offset(k, N, t)
            # (0 + a = a exactly: the sums start from their first term)
            if j == W - 1 and off > 0:
                s = real(0.0)
                for mm in range(1, off + 1):
                    s = s + R[k - mm, k]
                v = Pp.reflected(v, s)
            if j == 0 and off < 0:
                s = real(0.0)
                for mm in range(-off0, k, -1):
                    s = s + R[mm, k]
                v = Pp.reflected(v, s)
        return v

    return gather
