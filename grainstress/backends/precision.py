"""The state's floating-point precision (``run.precision``) as a value object, shared by plans and backends.

:class:`Precision` gives the type, its size, its rounding unit, its smallest normal and largest finite
numbers, and how many columns one Philox4x32 call serves (:mod:`grainstress.formulae.uniform`: four
float32 uniforms or two float64 ones per call).  It *is* the string ``"float32"`` or ``"float64"`` (a
``str`` subclass), so it keys the backends' per-precision tables and hashes as a plain name does.

>>> p = Precision("float32"); (p.itemsize, p.columns_per_call, p == "float32", p.numpy.__name__)
(4, 4, True, 'float32')
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae.uniform import COLUMNS_PER_CALL


class Precision(str):
    """``"float32"`` or ``"float64"``, with the numbers the kernels and guards need."""

    def __new__(cls, name: str):
        if name not in COLUMNS_PER_CALL:
            raise ValueError(f"run.precision: must be 'float32' or 'float64', got {name!r}")
        return super().__new__(cls, name)

    @property
    def numpy(self) -> type:
        """The NumPy scalar type (``np.float32`` or ``np.float64``)."""
        return np.float32 if self == "float32" else np.float64

    @property
    def single(self) -> bool:
        return self == "float32"

    @property
    def itemsize(self) -> int:
        """Bytes per value: 4 or 8."""
        return 4 if self == "float32" else 8

    @property
    def columns_per_call(self) -> int:
        """Columns served by one Philox4x32 call: 4 (one word per float32 uniform) or 2 (two per float64)."""
        return COLUMNS_PER_CALL[str(self)]

    @property
    def words_per_draw(self) -> int:
        """Philox words per uniform: 1 (float32) or 2 (float64)."""
        return 1 if self == "float32" else 2

    @property
    def eps(self) -> float:
        """The rounding unit (machine epsilon) of the type."""
        return float(np.finfo(self.numpy).eps)

    @property
    def tiny(self) -> float:
        """The smallest positive normal number of the type."""
        return float(np.finfo(self.numpy).tiny)

    @property
    def max(self) -> float:
        """The largest finite number of the type."""
        return float(np.finfo(self.numpy).max)

    def __reduce__(self):   # pickles (Dask) as the value object, not as a plain str
        return (Precision, (str(self),))
