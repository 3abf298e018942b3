"""Philox streams that several models share (the 4th counter word; see :mod:`.uniform`).

A model's own streams are defined in its plan (``STREAM_Q`` of the q-model, ``STREAM_P`` and
``STREAM_COEF`` of the tensorial models, ``STREAM_SPEED`` of the characteristics network); the
numbers never collide, so that one realisation's draws of different kinds are independent.
"""

STREAM_OVERLOAD = 1
"""The random top overload (``load.overload.kind = "random"``): row 0, draw 0."""
