"""Figures of a results file, for notebooks and the command line.

    import grainstress.plot as gp
    ax = gp.histogram("out.h5")        # P(u) with error bars and the Gamma law (uniform q)
    ax = gp.response(res, ax=my_axes)  # on axes of your own figure

Each of :func:`histogram`, :func:`response`, :func:`profile`, :func:`pressure` and
:func:`correlation` takes a :class:`~grainstress.results.Results` (or a results file's path) and
optional axes, draws on them (or on a new pyplot figure) and returns the Axes; ``ax.figure`` is
the Figure.  Error bars are standard errors from the spread between realisations; theory curves
come from the model registry.  Nothing here selects a matplotlib backend.  :func:`save` writes the
figure that fits the scene (or the one asked for) to a PNG.
"""
from grainstress.plot.fields import correlation, pressure, profile, response
from grainstress.plot.files import FIGURES, available, check_what, default_what, plot_histograms, save
from grainstress.plot.histogram import histogram
from grainstress.plot.theory import Curve, theory_curves

__all__ = ["histogram", "response", "profile", "pressure", "correlation", "save", "available", "default_what",
           "check_what", "plot_histograms", "FIGURES", "Curve", "theory_curves"]
