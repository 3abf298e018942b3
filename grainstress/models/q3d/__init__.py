"""The scalar q-model on 2+1-D lattices (``model.kind = "q3d"``): square (N = 4) and triangular/FCC
(N = 3) layers of W × W grains.  Scene section :mod:`.scene`, plan :mod:`.plan`, NumPy reference
:mod:`.numpy`, Warp :mod:`.warp`, Taichi :mod:`.taichi`, theory comparisons :mod:`.compare`."""
