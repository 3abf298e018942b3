"""``grainstress report``: the paper's figures regenerated from built-in scenes,
each beside its theory curve, as PNGs plus a markdown page.

Figures are registered in :data:`FIGURES`; each maker takes the size
(``"ci"`` or ``"full"``) and the output folder and returns a
:class:`~grainstress.report.figure.Figure` holding the PNG path, a caption
and the plotted data (so tests check content, not pixels).

Makers by section: :mod:`.scalar_figures` (2), :mod:`.pile_figures` (2.5),
:mod:`.disorder_figures` (3: ``Gwdfig``, ``Gsdfig``, ``Cvectfig``), :mod:`.layer_figures` (3: ``corr3D``, 2+1 D) and
:mod:`.tensorial_figures` (5: ``green``, ``histo3leg``), :mod:`.notension_figures` (``notension``: the
no-tension rules of issue 17 beside ``histo3leg``), :mod:`.restart_figures` (``restarts``: the characteristics
network's histogram under each reading of its restart, issue 17), :mod:`.cone_figures` (``coeff1``: eq.
``coeff1`` measured with band-limited noise where its approximation holds, issue 17), :mod:`.tail_figures`
(``tail``: the local tail exponent of bounded q beside the mean field of eq. ``recu`` and β, issue 17).
:mod:`grainstress.theory.lattice_disorder` holds the lattice counterparts of section 3's formulas that those
figures draw.
"""
from grainstress.report.build import FIGURES, build_report

__all__ = ["FIGURES", "build_report"]
