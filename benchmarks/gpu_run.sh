#!/usr/bin/env bash
# One GPU session, run after ../shared/gpu/pack has carried Warp/Taichi/pydantic/dask (bash .gpu/stage ...).
# The GPU image lacks pydantic, tomli-w and dask; pack them with:
#   ../shared/gpu/pack pydantic==2.13.4 pydantic-core==2.46.4 annotated-types==0.7.0 typing-inspection==0.4.2 \
#     tomli-w==1.2.0 dask==2026.11.0 distributed==2026.11.0 partd==1.4.2 locket==1.0.0 tblib==3.2.2 \
#     zict==3.0.0 tornado==6.6.2 dask-cuda==26.10.0
# then make the three staging calls it prints; the last one runs this script.
# Everything it measures lands in $OUT (logs, JSON, markdown).  Usage:
#   bash .gpu/stage 3 3 bash benchmarks/gpu_run.sh [smoke|bench|full]
set -uo pipefail
what=${1:-bench}
export PYTHONUNBUFFERED=1 MPLBACKEND=Agg NCCL_NVLS_ENABLE=0
mkdir -p "$OUT"
{
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv
  python3 -c "import warp as wp, taichi as ti, grainstress; wp.init(); print('warp', wp.config.version, 'cuda devices', wp.get_cuda_device_count(), 'taichi', ti.__version__)"
} > "$OUT/env.txt" 2>&1
cat "$OUT/env.txt"
# CUDA equivalence against the NumPy reference (the kernels' own CUDA tests)
GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 300 python3 -m pytest -q -p no:cacheprovider \
  tests/kernels/test_warp_equivalence.py tests/characteristics/test_warp_matches_numpy.py 2>&1 | tail -30 | tee "$OUT/cuda_tests.txt"
timeout 300 python3 -m pytest -q -p no:cacheprovider tests/kernels -m gpu 2>&1 | tail -20 | tee -a "$OUT/cuda_tests.txt"
if [ "$what" = smoke ]; then
  timeout 240 python3 -m benchmarks kernels --size gpu --backends warp,taichi --repeat 2 --out "$OUT" 2>&1 | tail -40
  exit 0
fi
timeout 420 python3 -m benchmarks kernels --size gpu --repeat 3 --out "$OUT" 2>&1 | tee "$OUT/kernels.log" | tail -60
if [ "$what" = full ]; then
  timeout 300 python3 -m benchmarks accuracy --size gpu --out "$OUT" 2>&1 | tail -30
  timeout 240 python3 -m benchmarks runner --gpu --backend warp --columns 32 --rows 256 --realisations 1048576 \
    --batch 262144 --workers 1 --out "$OUT" 2>&1 | tail -12
  timeout 240 python3 -m grainstress run default --gpus -o "$OUT/gpus.h5" --overwrite -q 2>&1 | tail -5
fi
