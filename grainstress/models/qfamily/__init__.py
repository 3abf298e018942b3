"""The q families of the scalar q-model, shared by the 2D model (``models/q``) and the 2+1-D one
(``models/q3d``): the ``model.q`` scene table (:mod:`.scene`), its resolution into a
:class:`~.plan.QFamily` (:mod:`.plan`), and the fractions of a grain on each backend
(:mod:`.numpy`, :mod:`.warp`, :mod:`.taichi`).  Not a model: it has no registry entry."""
