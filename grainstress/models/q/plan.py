"""The scalar q-model (Chicago model) as a kernel plan: what state it carries,
which random draws each grain makes, and which effects are compiled in.

State per realisation: one row of weights w[width] (eq. ``liudiscret``), and,
when a response is observed, one row of the weightless response channel
g[width] (eq. ``Q1``), which shares the q's of the loaded channel.

Random streams (the 4th Philox counter word):

* ``STREAM_Q`` (0): the q draws of every grain, draw index d < ``draws``;
* ``STREAM_OVERLOAD`` (1): the random top overload, row 0, draw 0.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.models.plan import ObservedPlan, base_effects, observed_fields, pile_effects, pile_fields
from grainstress.models.qfamily.plan import STREAM_Q, QFamily, resolve_family  # noqa: F401 (the q-model's names)

if TYPE_CHECKING:   # plans take a validated scene; they never import the scene package
    from grainstress.scene import Scene


@dataclass(frozen=True)
class QPlan(ObservedPlan):
    """Everything a q-model kernel is specialised on, derived from a scene.

    Hashable: kernels are cached on it.  Depths are 1-based (depth d is row
    d-1); arrays produced under this plan have these shapes:

    * w, g: (batch, width)
    * profile: (height,);  histogram: (len(hist_depths), bins)
    * response mean: (len(response_depths), width);  centroid: (height,)
    * correlation: (len(corr_depths), max_lag + 1)
    """

    periodic: bool
    family: QFamily
    corr_depths: tuple[int, ...]
    corr_max_lag: int
    outflow: bool
    fields: bool
    # section 2.5 geometry and texture (every backend; see ``features`` and the registry entry's ``features``)
    boundary: str = "periodic"          # periodic | open | reflecting | absorbing
    pile_c: float = 0.0                 # pile edge speed in columns per row (0: no pile)
    pile_cap: int = 0
    pile_center: float = 0.0            # x of the pile axis / bias axis, in columns
    bias_v0: float = 0.0                # Edwards drift V0 (lattice units a per row)
    bias_noise: float = 0.0
    pressure_depths: tuple[int, ...] = ()

    @property
    def legs(self) -> int:
        return self.family.legs

    @property
    def uses_rng(self) -> bool:
        return self.family.draws > 0 or self.overload.random or self.bias_noise > 0

    def features(self) -> set[str]:
        """Optional effects a backend must implement to run this plan (empty: the core model).

        ``absorbing`` walls are not listed: they are open sides whose outflow is observed.
        The backends that implement each effect: the ``features`` of the q entry of :mod:`grainstress.models.registry`.
        """
        out = set()
        if self.boundary == "reflecting":
            out.add("reflecting walls")
        if self.pile_c:
            out.add("sandpile")
        if self.bias_v0:
            out.add("Edwards bias")
        if self.pressure_depths:
            out.add("pressure profile")
        return out


    def effects(self) -> list[str]:
        """The effects compiled into the kernels, for ``validate`` and provenance."""
        out = [f"q-model N={self.legs}, q={self.family.describe()}, draws/grain={self.family.draws}",
               *base_effects(self)]
        if self.response:
            out.append(f"response channel (source column {self.response_source}, "
                       f"depths {list(self.response_depths)}, samples {self.response_samples}, centroid)")
        if self.profile:
            out.append("profile (mean, variance of w at every depth)")
        if self.hist_depths:
            out.append(f"histogram of w/<w> at depths {list(self.hist_depths)} "
                       f"({self.hist_bins} bins on [0, {self.hist_umax:g}))")
        if self.corr_depths:
            out.append(f"correlation C(x) at depths {list(self.corr_depths)}, lags 0..{self.corr_max_lag}")
        if self.outflow:
            out.append("outflow through open sides" if self.boundary == "open" else "load carried by the walls")
        out += pile_effects(self, "w")
        if self.bias_v0:
            out.append(f"Edwards bias V0 = {self.bias_v0:g} sign(x), noise {self.bias_noise:g} (draw 0 of stream 0)")
        if self.fields:
            out.append("full fields (first realisations)")
        return out


def plan_from_scene(scene: Scene) -> QPlan:
    """The q-model's plan of ``scene`` (a scene whose ``model.kind`` is ``q``)."""
    obs = scene.observe
    corr = obs.correlation
    return QPlan(
        **observed_fields(scene),
        periodic=scene.silo.boundary == "periodic",
        family=resolve_family(scene.model.q, scene.model.legs),
        corr_depths=tuple(obs.depths) if corr else (),
        corr_max_lag=corr.max_lag if corr else 0,
        outflow=obs.outflow,
        fields=obs.fields,
        **_geometry(scene),
    )


def _geometry(scene: Scene) -> dict:
    m = scene.model
    # the lattice unit a: the largest leg displacement, in columns
    out = {"boundary": scene.silo.boundary, **pile_fields(scene, a=(m.legs - 1) / 2.0)}
    if m.bias is not None:
        out.update(bias_v0=m.bias.V0, bias_noise=m.bias.noise)
    return out


__all__ = ["QPlan", "QFamily", "plan_from_scene", "resolve_family",
           "STREAM_Q", "STREAM_OVERLOAD"]
