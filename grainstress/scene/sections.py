"""The sections of a scene: silo, model, load, ensemble, observe, run.

Units: horizontal positions are in column spacings (the distance between
neighbouring grains of one row); depth is counted in grain layers, so the
top row has depth 1 and the bottom row depth ``silo.height``.  Weights are in
units of the grain weight unless ``load.grain_weight`` says otherwise.
"""
from __future__ import annotations

from typing import Annotated, Literal, Optional, Union

from pydantic import Field, field_validator

from grainstress.models.registry import SECTIONS
from grainstress.models.section import Section


class Silo(Section):
    """Lattice geometry: ``width`` columns by ``height`` rows.

    ``periodic`` sides wrap around; ``open`` sides lose the weight that
    leaves them, which is counted as outflow (an observable).  Silo walls
    (q-model): ``reflecting`` (frictionless) walls return to the edge column
    the weight that would leave; ``absorbing`` (fully rough) walls carry it
    away like open sides, and the weight they carry per row is the outflow
    observable.
    """

    width: int = Field(ge=2, le=1 << 26)
    height: int = Field(ge=1, le=1 << 24)
    boundary: Literal["periodic", "open", "reflecting", "absorbing"] = "periodic"


class Pile(Section):
    """A sandpile built from a point source: row t spans |x - x_c| <= c·(t + cap)·a.

    c = 1/tan φ with φ = ``slope_deg`` the angle of the slope with the
    horizontal (eq. ``eps``), in lattice units a = (N-1)/2 columns (the
    largest leg displacement), so that the lattice cone is c = 1: a slope
    steeper than 45° would lose weight through its surface and is refused.
    ``cap`` rows are cut off the apex, so the heap's top row already spans
    |x| <= c·cap·a (a heap on a base).  Grains, and their weight, exist only
    inside the pile.
    """

    slope_deg: float = Field(gt=0.0, lt=90.0)
    cap: int = Field(default=0, ge=0)
    center: Optional[int] = Field(default=None, ge=0)


# every model's own section (grainstress/models/<model>/scene.py), from the model registry
Model = Annotated[Union[SECTIONS], Field(discriminator="kind")]


class NoOverload(Section):
    kind: Literal["none"] = "none"


class UniformOverload(Section):
    """Constant overload B0 on every top grain (the `CSC` case)."""

    kind: Literal["uniform"] = "uniform"
    B0: float = Field(ge=-1e12, le=1e12)


class RandomOverload(Section):
    """Independent overload per top grain: mean + A0·ξ, ξ uniform with zero mean and unit variance.

    ξ = √3 (2u - 1); the `CFC` case is mean = 0, grain_weight = 0.
    """

    kind: Literal["random"] = "random"
    A0: float = Field(ge=0.0, le=1e12)
    mean: float = Field(default=0.0, ge=-1e12, le=1e12)


class PointOverload(Section):
    """A single force ``magnitude`` on top grain ``column``."""

    kind: Literal["point"] = "point"
    column: int = Field(ge=0)
    magnitude: float = Field(default=1.0, ge=-1e12, le=1e12)


Overload = Annotated[
    Union[NoOverload, UniformOverload, RandomOverload, PointOverload], Field(discriminator="kind")
]


class Load(Section):
    """Body force and top boundary condition."""

    grain_weight: float = Field(default=1.0, ge=0.0, le=1e12)
    overload: Overload = Field(default_factory=NoOverload)


class Ensemble(Section):
    """How many independent realisations, keyed by ``seed``, and the batch size."""

    realisations: int = Field(ge=1, le=1 << 32)
    seed: int = Field(default=0, ge=0, le=(1 << 32) - 1)
    batch: Union[Literal["auto"], int] = "auto"

    @field_validator("batch", mode="before")
    @classmethod
    def _batch(cls, v):
        if v == "auto" or (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 1 << 24):
            return v
        raise ValueError(f"ensemble.batch: must be 'auto' or an integer in [1, {1 << 24}], got {v!r}")


class Histogram(Section):
    """Fixed bins of u = w/<w>_d on [0, u_max), at every depth of ``observe.depths``.

    <w>_d is the nominal mean at depth d: d·grain_weight plus the mean
    overload per column (exact for periodic sides by weight conservation).
    """

    bins: int = Field(default=100, ge=1, le=1 << 20)
    u_max: float = Field(default=8.0, gt=0.0, le=1e6)


class Response(Section):
    """Point-source response G(x,t) (eq. ``Q1``) in a second, weightless channel.

    It shares the disorder of the loaded run.  ``source`` is the top column
    where a unit force is applied (default: the middle column); 2+1-D models
    (rows are W × W layers) also take ``source_y``, the source's line (default:
    the middle one), which 2D models refuse.  ``depths`` are where the averaged
    G and the ``samples`` single realisations are kept; the centroid [x](t) and
    <[x]²>(t) are recorded at every depth.
    """

    source: Optional[int] = Field(default=None, ge=0)
    source_y: Optional[int] = Field(default=None, ge=0)
    depths: tuple[int, ...] = ()
    samples: int = Field(default=3, ge=0, le=1024)

    @field_validator("depths", mode="after")
    @classmethod
    def _sorted(cls, v):
        return tuple(sorted(set(v)))


class Correlation(Section):
    """Connected two-point correlation C(x, d) for lags 0..max_lag at ``observe.depths``."""

    max_lag: int = Field(default=32, ge=0)


class Observe(Section):
    """What to measure.  Anything left out costs nothing at run time."""

    depths: tuple[int, ...] = ()
    histogram: Optional[Histogram] = None

    @field_validator("depths", mode="after")
    @classmethod
    def _sorted(cls, v):
        # stored in increasing order, once each: every backend labels rows by these values
        return tuple(sorted(set(v)))
    profile: bool = True
    response: Optional[Response] = None
    correlation: Optional[Correlation] = None
    outflow: bool = False
    pressure: bool = False      # w(x) over realisations at observe.depths (the pressure under a pile)
    fields: bool = False


class Run(Section):
    """Where and how to run: backend, device, floating-point precision and random generator.

    ``rng``: Philox4x32 with 10 rounds (Random123's default) or 7 (the fewest
    that pass BigCrush; 30 % fewer multiplies).  The counters and the word ->
    float maps are the same, so only the random numbers themselves differ.
    """

    backend: Literal["auto", "numpy", "warp", "taichi"] = "auto"
    device: Literal["auto", "cpu", "cuda"] = "auto"
    precision: Literal["float32", "float64"] = "float64"
    rng: Literal["philox4x32-10", "philox4x32-7"] = "philox4x32-10"
