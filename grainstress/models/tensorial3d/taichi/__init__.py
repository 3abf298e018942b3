"""The 2+1-D tensorial model on Taichi (CPU and CUDA)."""
