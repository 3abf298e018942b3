"""What every NumPy reference kernel shares: precision, Philox row draws, the loaded top row
and the unit point source of the response channel."""
from __future__ import annotations


import numpy as np

from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.backends.numpy.rng import row_uniforms


class ReferenceKernel:
    """Base of the NumPy kernels; ``rng_calls`` counts Philox row calls (none for a deterministic scene)."""

    backend = "numpy"
    device = "cpu"

    def __init__(self, plan):
        self.plan = plan
        self.real = plan.precision.numpy
        self.rng_calls = 0

    def _uniforms(self, rs, row, draw, stream, width=None):
        self.rng_calls += 1
        p = self.plan
        return row_uniforms(p.seed, rs, row, p.width if width is None else width, draw, stream, p.precision, p.rng)

    def loaded_top(self, rs: np.ndarray, body) -> np.ndarray:
        """Vertical force of the top row: ``body`` (width,) + the overload.  Shape (B, W), C order
        (so that reductions over it sum in the same order whatever the batch)."""
        p, real = self.plan, self.real
        # a fresh, writable (B, W) array: ascontiguousarray would return the read-only broadcast view itself
        # when B = 1 (a (1, W) view is already contiguous), and the overload is added in place below
        w = np.empty((len(rs), p.width), dtype=real)
        w[...] = body
        ov = p.overload
        if ov.kind == "uniform":
            w += real(ov.added)
        elif ov.random:
            u = self._uniforms(rs, 0, 0, STREAM_OVERLOAD)
            w += real(ov.added) + real(ov.amplitude) * (real(2.0) * u - real(1.0))
        elif ov.kind == "point":
            w[:, ov.column] += real(ov.added)
        return w

    def unit_source(self, B: int) -> np.ndarray:
        """δ(i - source): the response channel's top row, (B, W)."""
        g = np.zeros((B, self.plan.width), dtype=self.real)
        g[:, self.plan.response_source] = self.real(1.0)
        return g
