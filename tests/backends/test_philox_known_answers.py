"""Philox4x32-10 reproduces Random123's published known-answer vectors (kat_vectors),
and the word -> float maps are exact and documented."""
import numpy as np
import pytest

from grainstress.backends.numpy.prims import philox4x32_10, u01_f32, u01_f64
from grainstress.backends.numpy.rng import row_uniforms
from grainstress.backends.numpy.prims import PHILOX
from grainstress.testing.kat import PHILOX4X32_7_KAT, PHILOX4X32_10_KAT  # noqa: E402

KAT = PHILOX4X32_10_KAT  # Random123's kat_vectors (grainstress.testing.kat)


@pytest.mark.parametrize("ctr,key,expected", KAT)
def test_philox4x32_10_known_answer_vectors(ctr, key, expected):
    args = [np.array([v], dtype=np.uint32) for v in ctr + key]
    out = tuple(int(w[0]) for w in philox4x32_10(*args))
    assert out == expected


@pytest.mark.parametrize("ctr,key,expected", PHILOX4X32_7_KAT)
def test_philox4x32_7_known_answer_vectors(ctr, key, expected):
    # run.rng = "philox4x32-7": the 7-round vectors of the same kat_vectors file
    args = [np.array([v], dtype=np.uint32) for v in ctr + key]
    assert tuple(int(w[0]) for w in PHILOX["philox4x32-7"](*args)) == expected


def test_rng_knob_changes_the_numbers_not_the_word_allocation():
    z = lambda v: np.array([v], dtype=np.uint32)
    u7 = row_uniforms(9, np.array([3]), 5, 8, 0, 0, "float32", rng="philox4x32-7")
    u10 = row_uniforms(9, np.array([3]), 5, 8, 0, 0, "float32")
    w = PHILOX["philox4x32-7"](z(1), z(5), z(0), z(0), z(9), z(3))
    assert u7[0, 4:].tolist() == [float(u01_f32(x)[0]) for x in w]
    assert not np.array_equal(u7, u10)


def test_u01_maps_are_exact_and_open_interval():
    words = np.array([0, 1 << 9, 0xFFFFFFFF], dtype=np.uint32)
    u32 = u01_f32(words)
    assert u32.dtype == np.float32
    # (m + 1/2) 2^-23 with m = word >> 9: exact in float32, never 0 or 1
    assert u32.tolist() == [2.0 ** -24, 1.5 * 2.0 ** -23, 1.0 - 2.0 ** -24]
    hi = np.array([0, 0xFFFFFFFF], dtype=np.uint32)
    lo = np.array([0, 0xFFFFFFFF], dtype=np.uint32)
    u64 = u01_f64(hi, lo)
    assert u64.dtype == np.float64
    assert u64.tolist() == [2.0 ** -53, 1.0 - 2.0 ** -53]


def test_word_allocation_four_columns_per_call_in_float32():
    # column i of row t, draw d uses counter (i // 4, t, d, stream), word i % 4
    u = row_uniforms(seed=9, realisations=np.array([3]), row=5, width=8, draw=2, stream=0, precision="float32")
    z = lambda v: np.array([v], dtype=np.uint32)
    for blk in range(2):
        words = philox4x32_10(z(blk), z(5), z(2), z(0), z(9), z(3))
        expect = [float(u01_f32(w)[0]) for w in words]
        assert u[0, 4 * blk: 4 * blk + 4].tolist() == expect


def test_word_allocation_two_columns_per_call_in_float64():
    u = row_uniforms(seed=9, realisations=np.array([3]), row=5, width=4, draw=0, stream=1, precision="float64")
    z = lambda v: np.array([v], dtype=np.uint32)
    for blk in range(2):
        w = philox4x32_10(z(blk), z(5), z(0), z(1), z(9), z(3))
        assert u[0, 2 * blk] == u01_f64(w[0], w[1])[0]
        assert u[0, 2 * blk + 1] == u01_f64(w[2], w[3])[0]


def test_uniforms_depend_only_on_realisation_not_on_its_batch_neighbours():
    a = row_uniforms(1, np.arange(0, 40), 7, 33, 0, 0, "float64")
    b = row_uniforms(1, np.arange(17, 23), 7, 33, 0, 0, "float64")
    assert np.array_equal(a[17:23], b)


def test_uniform_moments_within_statistical_error():
    # 2^20 draws: mean 1/2 and variance 1/12 within 5 standard errors
    u = row_uniforms(4, np.arange(256), 0, 4096, 0, 0, "float64").ravel()
    n = u.size
    assert abs(u.mean() - 0.5) < 5 * np.sqrt(1 / 12 / n)
    assert abs(u.var() - 1 / 12) < 5 * np.sqrt(1 / 180 / n)
