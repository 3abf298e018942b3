"""The 2+1-D q-model on NVIDIA Warp: the kernels (:mod:`.kernels`), their spec and the host (:mod:`.kernel`)."""
