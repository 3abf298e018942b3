"""The 2+1-D tensorial model on NVIDIA Warp (CPU and CUDA)."""
