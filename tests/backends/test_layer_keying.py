"""The Philox keying of 2+1-D layers (:func:`grainstress.formulae.uniform.layer_draw`) is the same on
every backend, and extends the 2D keying: line j = 0 of a layer draws exactly the 2D row.

Exact comparisons: counters and the word -> float maps are integer operations and one IEEE
rounding, the same on every backend, so the uniforms agree bit for bit.
"""
import numpy as np
import pytest

from grainstress.backends.numpy.rng import layer_uniforms, row_uniforms

SEED, ROW, W, DRAWS, STREAM = 12345, 7, 10, 3, 0
NB = 4
RS = np.arange(5, 5 + NB)


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_line_zero_is_the_2d_row_and_lines_differ(precision):
    for d in range(DRAWS):
        lay = layer_uniforms(SEED, RS, ROW, W, d, STREAM, precision)
        np.testing.assert_array_equal(lay[:, 0], row_uniforms(SEED, RS, ROW, W, d, STREAM, precision))
        # every grain of every line and draw has its own counter: no two uniforms coincide
        assert len(np.unique(lay)) == lay.size


def _warp_layer(precision):
    wp = pytest.importorskip("warp")
    from grainstress.backends.warp import philox

    wp.init()
    K = 4 if precision == "float32" else 2
    load, u = philox.layer_loader(DRAWS), philox.uniform(precision, DRAWS)
    real = wp.float32 if precision == "float32" else wp.float64

    @wp.kernel(enable_backward=False, module=f"test_layer_keying_{precision}")
    def draw(out: wp.array4d(dtype=real), r0: int):
        b, j, c = wp.tid()
        m = load(wp.uint32(SEED), wp.uint32(r0 + b), c, ROW, j, STREAM)
        for d in range(DRAWS):
            for s in range(K):
                if c * K + s < W:
                    out[d, b, j, c * K + s] = u(m, d, s)

    out = wp.zeros((DRAWS, len(RS), W, W), dtype=real, device="cpu")
    wp.launch(draw, dim=(len(RS), W, -(-W // K)), inputs=[out, int(RS[0])], device="cpu")
    return out.numpy()


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_warp_layer_loader_matches_numpy(precision):
    got = _warp_layer(precision)
    for d in range(DRAWS):
        np.testing.assert_array_equal(got[d], layer_uniforms(SEED, RS, ROW, W, d, STREAM, precision))


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_taichi_layer_draws_match_numpy(precision):
    ti = pytest.importorskip("taichi")
    from grainstress.backends.taichi import runtime
    from grainstress.backends.taichi.layer_draws import make_layer_draws

    runtime.ensure(runtime.current() or "cpu")
    K = 4 if precision == "float32" else 2
    real = ti.f32 if precision == "float32" else ti.f64
    draws = make_layer_draws(precision, DRAWS, STREAM)
    out = ti.ndarray(real, shape=(DRAWS, len(RS), W, W))

    @ti.kernel
    def fill(o: ti.types.ndarray(), r0: ti.i32):
        for b, j, c in ti.ndrange(NB, W, -(-W // K)):
            u = draws(ti.u32(SEED), r0 + b, ROW, j, c)
            for d in ti.static(range(DRAWS)):
                for s in ti.static(range(K)):
                    if c * K + s < W:
                        o[d, b, j, c * K + s] = u[s, d]

    fill(out, int(RS[0]))
    got = out.to_numpy()
    for d in range(DRAWS):
        np.testing.assert_array_equal(got[d], layer_uniforms(SEED, RS, ROW, W, d, STREAM, precision))
