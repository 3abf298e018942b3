"""Philox4x32-10 (Salmon et al., SC'11, "Random123"), written once for every backend.

Counter (c0, c1, c2, c3) and key (k0, k1) are uint32 words.  grainstress uses

* key     = (seed, realisation)
* counter = (column block, row, draw index, stream)

so a random number depends only on (seed, realisation, row, column, draw),
never on batch size, thread order or worker count.  One call yields four
32-bit words; see :mod:`grainstress.formulae.uniform` for how they are spent.

Two round counts are offered (scene key ``run.rng``): ten, Random123's
default, and seven, the fewest rounds for which Salmon et al. (Table 2)
found Philox4x32 "Crush-resistant" (it passes TestU01's BigCrush); ten
keeps their safety margin of three rounds.  Seven rounds cost 30 % fewer
multiplies; the accuracy benchmark's ``rng`` study shows what that buys.

Free names: ``u32``, ``u64`` (unsigned casts that wrap modulo 2^32 / 2^64) and ``lo32(p, a, b)``, the low
32 bits of the product p = a·b.  NumPy and Warp truncate p (NVRTC then makes both words with one
IMAD.WIDE, where a second product would not be merged with the first); Taichi on CUDA multiplies a·b
again in 32 bits, because LLVM, handed the truncated p, keeps the 64-bit value and widens the round's xors
to 64 bits (a ``mul.wide`` beside a separate ``mul.hi``, ``xor.b64`` and ``cvt``; the counts are in
benchmarks/RESULTS.md §0, eleventh session).  The words are the same either way.
"""

PHILOX_M0 = 0xD2511F53
PHILOX_M1 = 0xCD9E8D57
PHILOX_W0 = 0x9E3779B9
PHILOX_W1 = 0xBB67AE85


def mulhilo(a, b):
    """High and low 32-bit words of the 64-bit product a*b."""
    p = u64(a) * u64(b)
    return u32(p >> u64(32)), lo32(p, a, b)


def philox_round(c0, c1, c2, c3, k0, k1):
    """One Philox4x32 round (Random123 ``_philox4x32round``)."""
    hi0, lo0 = mulhilo(u32(PHILOX_M0), c0)
    hi1, lo1 = mulhilo(u32(PHILOX_M1), c2)
    return hi1 ^ c1 ^ k0, lo1, hi0 ^ c3 ^ k1, lo0


def philox4x32_10(c0, c1, c2, c3, k0, k1):
    """Ten rounds with the Weyl key schedule; returns the four output words.

    Unrolled by hand: both kernel compilers then see straight-line code.
    """
    w0 = u32(PHILOX_W0)
    w1 = u32(PHILOX_W1)
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    return c0, c1, c2, c3


def philox4x32_7(c0, c1, c2, c3, k0, k1):
    """Seven rounds (Random123 ``philox4x32_R(7, ...)``), the same key schedule; unrolled by hand."""
    w0 = u32(PHILOX_W0)
    w1 = u32(PHILOX_W1)
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    k0 = k0 + w0
    k1 = k1 + w1
    c0, c1, c2, c3 = philox_round(c0, c1, c2, c3, k0, k1)
    return c0, c1, c2, c3


# run.rng -> the name of its function here (every backend binds both)
GENERATORS = {"philox4x32-10": "philox4x32_10", "philox4x32-7": "philox4x32_7"}
