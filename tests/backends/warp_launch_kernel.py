"""A Warp kernel for tests/backends/test_warp_launch_inputs.py (Warp needs kernels in an importable file)."""
import warp as wp


@wp.kernel
def axpy(y: wp.array(dtype=float), x: wp.array(dtype=float), a: float, shift: int):
    i = wp.tid()
    y[i] = y[i] + a * x[(i + shift) % x.shape[0]]
