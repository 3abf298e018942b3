"""The lattice counterparts of the section 3 calculations (grainstress/theory/lattice_disorder.py)."""
import numpy as np

from grainstress.theory import lattice_disorder as lt


def test_lattice_noise_of_adjacent_rows_does_not_act():
    # Itô on the lattice: with blocks of 1 or 2 rows the second-order term vanishes identically, and
    # the continuum mapping gives sigma = 0 there (grainstress/theory/lattice_disorder.py)
    for L in (1, 2):
        x, R0, R2 = lt.random_symmetric_response(0.6, 0.3, L, 20, 64)
        assert np.abs(R2).max() < 1e-15
        assert lt.paper_disorder(0.3, L)[0] == 0.0
    x, R0, R2 = lt.random_symmetric_response(0.6, 0.3, 4, 40, 128)
    assert abs(R0.sum() - 1) < 1e-12 and abs(R2.sum()) < 1e-12        # weight conserved at each order
    assert np.abs(R2).max() > 1e-4
    # bare: the peaks move at c0 and spread as (1 - c0^2) t exactly (the halves overlap by ~1e-13 at t = 40)
    c0, V0 = lt.half_moments(x, R0, 40)
    assert abs(c0 - np.sqrt(0.6)) < 1e-9 and abs(V0 - 0.4 * 40) < 1e-6       # (FFT rounding in the tails)
