"""``grainstress compare`` on a 2+1-D q-model results file: every exact lattice result applies and passes.

The comparisons (:mod:`grainstress.models.q3d.compare`) carry their own verdict (Bonferroni at
family-wise level 1e-3 over each comparison's points, errors from the spread between realisations,
:mod:`grainstress.comparison`): a correct model passes each with probability >= 0.999.
"""
import grainstress
from grainstress.compare import check, comparisons
from tests.models.q3d.helpers import scene


def test_every_exact_result_applies_and_passes():
    s = scene(width=16, height=24, lattice="triangular", realisations=256, batch=256, depths=[4, 24],
              overload={"kind": "random", "A0": 0.5, "mean": 1.0})
    comps = comparisons(grainstress.run(s))
    names = {c.name.split(" ")[0] for c in comps}
    assert {"profile", "response", "radial", "centroid", "correlation"} <= names, names
    assert check(comps), [(c.name, c.verdict()) for c in comps if c.verdict().passed is not True]
