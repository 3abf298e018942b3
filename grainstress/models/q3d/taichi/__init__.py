"""The 2+1-D q-model on Taichi (CPU, multi-threaded, or CUDA): kernels :mod:`.program`, host :mod:`.kernel`."""
