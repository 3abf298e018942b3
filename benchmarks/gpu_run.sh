#!/usr/bin/env bash
# One GPU session, run after ../shared/gpu/pack has carried Warp/Taichi/pydantic/dask (bash .gpu/stage ...).
# The GPU image lacks pydantic, tomli-w and dask; pack them with:
#   ../shared/gpu/pack pydantic==2.13.4 pydantic-core==2.46.4 annotated-types==0.7.0 typing-inspection==0.4.2 \
#     tomli-w==1.2.0 dask==2026.11.0 distributed==2026.11.0 partd==1.4.2 locket==1.0.0 tblib==3.2.2 \
#     zict==3.0.0 tornado==6.6.2 dask-cuda==26.10.0
# then stage with benchmarks/gpu_stage.sh (not .gpu/stage: the chunks must outlive the tree sync):
#   run carry=[".gpu/part1"] 'bash benchmarks/gpu_stage.sh 1 3'
#   run carry=[".gpu/part2"] 'bash benchmarks/gpu_stage.sh 2 3'
#   run carry=[".gpu/part3"] 'bash benchmarks/gpu_stage.sh 3 3 bash benchmarks/gpu_run.sh kernels'
# and each later call on the warm machine: 'bash benchmarks/gpu_stage.sh 0 3 bash benchmarks/gpu_run.sh PHASE'.
# Each phase fits the device tool's 10-minute call and leaves at most 8 files in $OUT (the tool's limit).
#   probe     CUDA equivalence of the register schemes, `python -m benchmarks.probe` (where the time
#             goes: marginal-row rates of scheme / RNG / block-size variants) and Nsight Compute on
#             the q-model and tensorial REG kernels
#   kernels   `python -m benchmarks kernels --size gpu` on the narrow shapes with the JAX/CuPy/Taichi peers
#   kernels2  the same on the 1024-column and 2^22-column shapes, and the tensorial kernels
# Short phases, one issue each, for when lent machines are taken back mid-call (third session: four
# times, each early in a call that ran work):
#   probe2    the probe's main cases only
#   final4    medium/wide q-model with peers, tensorial narrow, the runner (fourth session's last call)
#   t4b       the tensorial register bound (probe) and the tensorial CUDA tests again
#   t4        tensorial narrow32 (REG, SWEEP, Taichi) and the tensorial CUDA equivalence tests
#   q3        a short probe and the 2^22-column shape with every peer
#   cudatests the CUDA equivalence tests of features, tensorial, Taichi, characteristics, REG/TILE
#   i7        the runner end to end on the GPU and `run --gpus`
#   i6        accuracy on the GPU, validation --full, report --full
#   layout    issue 14: the kernel rates of the tree before the model-first layout (commit 331cb53, carried as
#             .baseline/old.tar.gz: carry=[".baseline"]; make it with `mkdir -p .baseline && echo /.baseline/ >>
#             .git/info/exclude && git archive 331cb53 grainstress benchmarks tests | gzip > .baseline/old.tar.gz`,
#             and .baseline/new.tar.gz the same way from the commit to measure) and of this tree, in the same call, q-model and
#             tensorial narrow32/narrow/wide, Warp auto (ROUNDS=2 repeats the pair)
#   cuda14    the CUDA equivalence suites of every model (Warp and Taichi) after the layout move
#   ceiling   issue 19: the hand-written CUDA C++ REG kernel (benchmarks/cuda_ceiling/qreg.cu, built with nvcc in
#             the call) checked against NumPy on CUDA (same counts, same bits) and timed beside Warp auto/REG in
#             one process on narrow32 and narrow, f32/f64, then the ceiling with Philox-7 (5 files)
#   endtoend  issue 19: `python -m benchmarks endtoend --gpu`: `grainstress run` on 4e6 x 32 x 1024 (histogram)
#             and on 32768 x 1024 x 1024 (every observer) against the kernel benchmark of the shapes (5 files)
#   tail      issue 17, part 3: `python -m benchmarks.far_tail --size gpu`: the local tail exponent of bounded q
#             (N = 2, 3; q_max = 0.8, 0.7) from 1.0e10 sites at depth, with the mean field (4 files, < 2 minutes)
# Order for the next session: probe (or probe2), t4, q3, cudatests, i7, i6.
#   s7a/s7b/s7c  the seventh session's three calls (each phase's comment says what it runs).  Staged in two
#             calls: the same xz archive re-split into 2 chunks of 53.4 MB (GPU_CHUNK_BYTES=53400000; .gpu/part1..2),
#             `bash benchmarks/gpu_stage.sh 1 2`, then carry=[".gpu/part2", ".baseline"]
#             `bash benchmarks/gpu_stage.sh 2 2 bash benchmarks/gpu_run.sh s7a`
#   s8a/s8b   the eighth session's two calls after the first staging call (part 2 carried with s8a):
#             s8a issue 14's old/new rates, issue 15's 2+1-D rates with the JAX peer, issue 19's Taichi q-model
#             (reg and sweep) beside Warp; s8b every CUDA equivalence suite, then the 1024^3 x 64 q3d run
#   cudataichi the Taichi CUDA suites, one file and timeout each (the Warp ones passed in the eighth session)
#   q3dprobe  the 2+1-D q-model's rate per q family and thread geometry (benchmarks/q3d_probe.py)
#   s9b       q3dprobe, then the 2+1-D tensorial rates (issue 15); s9c the far tail and the restart table (17)
#   s10       old/new rates on the wide shape (14), the q3d rates and CUDA equivalence at the new strips (15)
#   restart   issue 17.1's table at --size gpu, resumable: each call adds ~11 cases to
#             benchmarks/results/gpu-restart-table.jsonl (copy $OUT/restart_table.jsonl back after the call)
#   charprof  where a characteristics generation's time goes at the table's size (cProfile, nsys if present)
#   full17/full17b  issue 17's tests at --full size (parts 1, 3, 4; part 2's cone width and figure coeff1)
#   t10a/t10c the tenth session's calls: t10a (issue 19: s7c with shorter limits) carried with part 2, then
#             t10c (CUDA suites of the changed kernels, benchmarks/taichi_gap.py with ncu, the q3d families),
#             then restart with the time left (LIMIT=seconds)
# Twelfth session: staged with benchmarks/gpu_stage_split.sh (Warp in chunks w1, w2, Taichi in t): w1, then w2 with
# t12a, then t with t12x (its Taichi suite cut by the budget).  Next session: w1, w2 with t11e (the rooflines,
# never run; CASES=... NCU_LIMIT=...), t with t12x (SUITE_LIMIT=130) and t12y, then endtoend on both scenes
# (--repeat-cli 2 is now the GPU default).
# Order for the twelfth session (staging in three chunks: `bash benchmarks/gpu_stage.sh K 3`, carry .gpu/partK):
# t12x with part 3 (the q Taichi CUDA suite after the lo32 Philox change, TILE rows per launch, Taichi reg against
# Warp), t12a (the every-observer CLI with the new writer, each observer's cost, the response's variants), t12y (the
# other Taichi CUDA suites), then t11e (the rooflines, never run yet; CASES=... for a subset) with what is left.
# Order for the eleventh session: t11a (with part 2), t11c (17's report figures at --full), t11b, t11d, t11e, then the cone
# width at the gpu size if t11a's 1/16 run says it fits a call, then restart for cic at Δ = 0.2, t_D >= 10
# (READINGS=cic DELTAS=0.2 TDS=10,20,50), then the CUDA suites of whatever kernel changed.
# Order planned in the ninth session: q3dprobe (the new strips and the spacings sampler, 15), s7c with the new
# pre-merge (19), charprof, full17, full17b (17.2; replaces s7d), then restart as often as time allows
# (17.1: 36 cases of the two settling readings).
# Order for the next session (each one call, ~5-10 min, after `bash benchmarks/gpu_stage.sh 1 2` and part 2
# carried with the first): cudataichi (closes issue 14's CUDA check), s9b, s9c, s7d (the cone width), s7c (19).
set -uo pipefail
what=${1:-kernels}
export PYTHONUNBUFFERED=1 MPLBACKEND=Agg NCCL_NVLS_ENABLE=0
mkdir -p "$OUT"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/env.txt" 2>&1
python3 -c "import warp as wp, grainstress; wp.init(); print('warp', wp.config.version, 'cuda devices', wp.get_cuda_device_count()); import taichi as ti; print('taichi', ti.__version__)" 2>&1 | grep -v "^Module\|^Warp\|^   \|^ *\"" | tail -4 >> "$OUT/env.txt"
cat "$OUT/env.txt"
# every model's CUDA equivalence suites (2D and 2+1-D, Warp and Taichi)
CUDA_SUITES="tests/models/q/test_warp_equivalence.py tests/models/q/test_warp_features_equivalence.py
  tests/models/tensorial/test_warp_equivalence.py tests/models/tensorial/test_taichi_equivalence.py
  tests/models/q/test_taichi_cuda.py tests/models/characteristics/test_warp_matches_numpy.py
  tests/backends/test_warp_reduce_layout.py tests/models/q3d/test_warp_equivalence.py
  tests/models/tensorial3d/test_backend_equivalence.py tests/models/test_3d_taichi_cuda.py"
tests() {  # the CUDA cases of the given test files, quiet
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout "$1" python3 -m pytest -q -p no:cacheprovider -x "${@:2}" 2>&1 | tail -15
}
bench() {  # python -m benchmarks kernels on the GPU: SECONDS OUTDIR ARGS...
  timeout "$1" python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --max-slow-sites 5e7 \
    --out "$OUT/$2" "${@:3}" 2>&1 | tee "$OUT/$2.log" | grep -v "^|" | tail -40
}
NCU_DEFAULT="SpeedOfLight Occupancy LaunchStats WarpStateStats SchedulerStats ComputeWorkloadAnalysis InstructionStats"
ncu_launches() {  # Nsight Compute: SECONDS OUTFILE REGEX SKIP COUNT COMMAND... (the COUNT launches of kernels
  # matching REGEX after the first SKIP; sections: $NCU_SECTIONS, default $NCU_DEFAULT), the report to OUTFILE
  local ncu sec args=(); ncu=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu /usr/local/cuda/bin/ncu 2>/dev/null | head -1)
  [ -n "$ncu" ] || { echo "no ncu" > "$2"; return; }
  for sec in ${NCU_SECTIONS:-$NCU_DEFAULT}; do args+=(--section "$sec"); done
  timeout "$1" "$ncu" --clock-control none --kernel-name "regex:$3" --launch-skip "$4" --launch-count "$5" \
    "${args[@]}" "${@:6}" > "$2" 2>&1
}
ncu_one() {  # Nsight Compute on the first full-size sweep launch of one probe case: CASE OUTFILE
  ncu_launches 80 "$OUT/$2" sweep 1 1 python3 -m benchmarks.probe --cases "$1" --rows 64,128 --repeat 1 --out /tmp/ncu-probe
  grep -E "Registers Per|Achieved Occupancy|Theoretical Occupancy|Compute \(SM\) Th|Memory Th|Issue Slots Busy|No Eligible|Executed Ipc A|Warp Cycles Per Issued|Block Limit Reg|Duration" "$OUT/$2" | head -20
}
old_new_rates() {  # issue 14: Warp auto (q-model, tensorial), the pre-layout tree then the snapshot: [SHAPES [SECONDS]]
  local keep=/tmp/grainstress-gpu tree shapes=${1:-narrow32,narrow} limit=${2:-90}
  rm -rf /tmp/base /tmp/new && mkdir -p /tmp/base /tmp/new && tar -C /tmp/base -xzf .baseline/old.tar.gz
  tar -C /tmp/new -xzf .baseline/new.tar.gz
  for tree in base new; do
    (cd "/tmp/$tree" && PYTHONPATH="$keep/site:/tmp/$tree" timeout "$limit" python3 -m benchmarks kernels --size gpu \
      --repeat 3 --devices cuda --backends warp --schemes none --models q,tensorial --shapes "$shapes" \
      --out "/tmp/k_$tree" 2>&1 | grep "G/s" | sed "s/^/$tree: /" | tee -a "$OUT/layout.txt")
    cp "/tmp/k_$tree/kernels.json" "$OUT/kernels_${tree}_$shapes.json" 2>/dev/null
  done
}
premerge_cli_ceiling() {  # issue 19: the pre-merge's CUDA bits and per-batch cost, the CLI against the kernel
  # (4e6 x 32 x 1024), the CUDA C++ ceiling; the four arguments are the steps' time limits in seconds
  tests "$1" tests/backends/test_warp_premerge.py tests/runners/test_premerge_overlap.py | tee "$OUT/premerge_tests.txt"
  timeout "$2" python3 -m benchmarks premerge --gpu --columns 32 --rows 256 --realisations 4194304 --batch 262144 \
    --out "$OUT/premerge_hist" 2>&1 | tail -14
  timeout "$3" python3 -m benchmarks endtoend --gpu --scenes ensemble --out /tmp/e2e_ens 2>&1 \
    | tee "$OUT/endtoend_ensemble.log" | tail -8
  cp /tmp/e2e_ens/endtoend.json "$OUT/endtoend_ensemble.json" 2>/dev/null
  timeout "$4" python3 -m benchmarks.cuda_ceiling --repeat 3 --out /tmp/ceiling 2>&1 | tee "$OUT/ceiling.log" | tail -30
  cp /tmp/ceiling/ceiling.md /tmp/ceiling/ceiling.json "$OUT/" 2>/dev/null
}
case "$what" in
probe)  # where the time goes (benchmarks/probe.py), Nsight Compute on the REG kernels (6 files)
  tests 120 tests/models/q/test_warp_equivalence.py -k "reg or tile or philox7" | tee "$OUT/cuda_tests.txt"
  timeout 300 python3 -m benchmarks.probe --out "$OUT" 2>&1 | grep -v "^ \|^Warp\|^$" | tail -25
  ncu_one "reg f32" ncu_q_reg_f32.txt
  ncu_one "tensorial reg f32" ncu_t_reg_f32.txt
  ;;
t4)  # issue 4: the tensorial kernels on narrow32 (REG against SWEEP, Taichi) and their CUDA equivalence tests
  bench 170 tensorial --shapes narrow32 --models tensorial --backends numpy,warp,taichi --schemes sweep
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 170 python3 -m pytest -q -p no:cacheprovider \
    tests/models/tensorial/test_warp_equivalence.py tests/models/tensorial/test_taichi_equivalence.py \
    -k "not cpu_layout" 2>&1 | tail -15 | tee "$OUT/tests_tensorial.txt"
  ;;
q3)  # issue 3: where the q-model time goes (short probe) and the 2^22-column shape with every peer
  timeout 170 python3 -m benchmarks.probe --out "$OUT" --cases "reg f32,reg1 f32,reg f32 fixed q,reg f32 W16,\
reg1 f32 W64,reg f64,reg1 f64" 2>&1 | grep "G/s"
  bench 230 kernels_wide --shapes wide --models q --schemes philox4x32-7
  ;;
i7)  # issue 7: the runner end to end on the GPU and run --gpus (dask-cuda)
  timeout 90 python3 -m benchmarks runner --gpu --backend warp --columns 32 --rows 256 --realisations 1048576 \
    --batch 262144 --workers 1 --precision float32 --out "$OUT/runner" 2>&1 | tail -12
  timeout 90 python3 -m grainstress run default --gpus -o /tmp/gpus.h5 --overwrite 2>&1 | tail -5 | tee "$OUT/gpus.txt"
  ;;
i6)  # issue 6: accuracy on the GPU, validation --full, report --full
  timeout 150 python3 -m benchmarks accuracy --size gpu --out "$OUT/accuracy" 2>&1 | tail -30
  timeout 200 python3 -m pytest -q -p no:cacheprovider --full tests/validation -m "slow or not slow" \
    --durations=10 2>&1 | tail -30 | tee "$OUT/validation_full.txt"
  timeout 200 python3 -m grainstress report /tmp/report --full 2>&1 | tail -15
  tar -C /tmp -czf "$OUT/report_full.tar.gz" report 2>/dev/null
  ;;
t4b)  # issue 4 (fourth session): the tensorial register bound (REG against SWEEP at 128 words of row state)
  # and the tensorial CUDA equivalence tests after the peak-width error-bar fix
  timeout 200 python3 -m benchmarks.probe --out "$OUT" --cases "tensorial reg f32,tensorial reg f64,\
tensorial reg f64 W32,tensorial sweep f64 W32,tensorial reg f32 W64,tensorial sweep f32 W64" 2>&1 | grep "G/s"
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 200 python3 -m pytest -q -p no:cacheprovider \
    tests/models/tensorial/test_warp_equivalence.py tests/models/tensorial/test_taichi_equivalence.py \
    -k "not cpu_layout" 2>&1 | tail -15 | tee "$OUT/tests_tensorial.txt"
  ;;
final4)  # fourth session, last call (8 files): the per-row reductions/download and the effect table after their
  # fix, the q-model medium/wide shapes with TILE's 32-column float32 strips and the peers, the tensorial
  # narrow shapes under the raised register bound, the runner after its file fix
  timeout 40 python3 -m benchmarks.probe --reductions --device cuda --out "$OUT" 2>&1 | tail -8
  timeout 90 python3 -m benchmarks effects --backend warp --device cuda --silos 262144 --columns 32 --rows 1024 \
    --repeat 2 --out /tmp/effects 2>&1 | tail -16 && cp /tmp/effects/effects.md "$OUT/effects.md"
  tests 60 tests/models/q/test_warp_equivalence.py tests/backends/test_warp_reduce_layout.py \
    -k "open_N3 or tile_f64 or host_copies or granule_index" | tee "$OUT/cuda_tests.txt"
  timeout 100 python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --max-slow-sites 5e7 \
    --shapes medium,wide --models q --backends numpy,warp,peers --schemes philox4x32-7 --out /tmp/kmw 2>&1 \
    | grep "G/s"; cp /tmp/kmw/kernels.md "$OUT/kernels_mw.md"
  timeout 60 python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --models tensorial \
    --shapes narrow32,narrow --backends warp --schemes sweep --out /tmp/kt 2>&1 | grep "G/s"; cp /tmp/kt/kernels.md "$OUT/tensorial.md"
  timeout 40 python3 -m benchmarks runner --gpu --backend warp --columns 32 --rows 256 --realisations 1048576 \
    --batch 262144 --workers 1 --precision float32 --out /tmp/runner 2>&1 | tail -8
  cp /tmp/runner/runner.md "$OUT/runner.md"
  ;;
probe2)  # the probe's main cases only, nothing else (a short call: lent machines were taken back mid-call)
  timeout 300 python3 -m benchmarks.probe --out "$OUT" --cases "reg f32,reg f32 block 128,reg f32 philox-7,\
reg f32 fixed q,reg1 f32,reg1 f32 fixed q,reg f32 W16,reg f64,reg1 f64,reg1 f32 W64,tensorial reg f32,\
tensorial reg f64" 2>&1 | grep -v "^ \|^Warp\|^$" | tail -25
  ;;
cudatests)  # the CUDA equivalence tests not run yet (features, tensorial, Taichi, characteristics)
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 280 python3 -m pytest -q -p no:cacheprovider \
    tests/models/q/test_warp_features_equivalence.py tests/models/tensorial/test_warp_equivalence.py \
    tests/models/q/test_taichi_cuda.py tests/models/characteristics/test_warp_matches_numpy.py \
    tests/models/tensorial/test_taichi_equivalence.py -k "not cpu_layout" 2>&1 | tail -25 | tee "$OUT/tests.txt"
  tests 120 tests/models/q/test_warp_equivalence.py -k "reg or tile or philox7" | tee "$OUT/cuda_tests.txt"
  ;;
kernels)  # the narrow shapes with every peer, what the RNG costs (4 files)
  bench 400 kernels_narrow --shapes narrow,narrow32 --models q --schemes philox4x32-7,fixed
  ;;
kernels2)  # the 1024-column and 2^22-column shapes, the tensorial kernels, what each effect costs (8 files)
  bench 300 kernels_wide --shapes medium,wide --models q --schemes philox4x32-7
  bench 220 tensorial --shapes narrow,narrow32,wide --models tensorial --backends numpy,warp,taichi --schemes sweep
  timeout 120 python3 -m benchmarks effects --backend warp --device cuda --silos 262144 --columns 32 --rows 1024 \
    --out /tmp/effects 2>&1 | tail -16 && cp /tmp/effects/effects.md "$OUT/effects.md"
  ;;
layout)  # issue 14: before/after rates in one call (the old tree first, then this one)
  keep=/tmp/grainstress-gpu
  rm -rf /tmp/base /tmp/new && mkdir -p /tmp/base /tmp/new && tar -C /tmp/base -xzf .baseline/old.tar.gz
  # "new": a committed snapshot (.baseline/new.tar.gz, git archive of the commit measured) if carried, else this tree
  if [ -f .baseline/new.tar.gz ]; then tar -C /tmp/new -xzf .baseline/new.tar.gz; else cp -r grainstress benchmarks /tmp/new/; fi
  for round in $(seq 1 "${ROUNDS:-1}"); do
    for tree in base new; do
      dir=/tmp/$tree
      (cd "$dir" && PYTHONPATH="$keep/site:$dir" timeout 150 python3 -m benchmarks kernels --size gpu --repeat 3 \
        --devices cuda --backends warp --schemes none --models q,tensorial --shapes narrow32,narrow,wide \
        --out "/tmp/k_${tree}_$round" 2>&1 | grep "G/s" | sed "s/^/$tree $round: /")
      cp "/tmp/k_${tree}_$round/kernels.json" "$OUT/kernels_${tree}_$round.json" 2>/dev/null
    done
  done
  ;;
close14)  # issue 14 in one short call (for a session with little device time left): the old/new Warp auto rates
  # on narrow32 and narrow (q-model and tensorial), then the CUDA equivalence suites; every result lands in $OUT
  # as it is made, so that a call cut short by the device budget still brings back what it measured
  old_new_rates
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 300 python3 -m pytest -q -p no:cacheprovider \
    tests/models/q/test_warp_equivalence.py tests/models/q/test_warp_features_equivalence.py \
    tests/models/tensorial/test_warp_equivalence.py tests/models/tensorial/test_taichi_equivalence.py \
    tests/models/q/test_taichi_cuda.py tests/models/characteristics/test_warp_matches_numpy.py \
    tests/backends/test_warp_reduce_layout.py -k "not cpu_layout" > "$OUT/cuda_tests.txt" 2>&1
  tail -25 "$OUT/cuda_tests.txt"
  ;;
cuda14)  # issue 14: the CUDA equivalence suites of every model after the move
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 500 python3 -m pytest -q -p no:cacheprovider \
    tests/models/q/test_warp_equivalence.py tests/models/q/test_warp_features_equivalence.py \
    tests/models/tensorial/test_warp_equivalence.py tests/models/tensorial/test_taichi_equivalence.py \
    tests/models/q/test_taichi_cuda.py tests/models/characteristics/test_warp_matches_numpy.py \
    tests/backends/test_warp_reduce_layout.py -k "not cpu_layout" 2>&1 | tail -25 | tee "$OUT/cuda_tests.txt"
  ;;
ceiling)  # issue 19: the CUDA C++ ceiling against Warp (nvcc build ~1 min; 5 files)
  timeout 420 python3 -m benchmarks.cuda_ceiling --repeat 3 --out /tmp/ceiling 2>&1 | tee "$OUT/ceiling.log" | tail -30
  cp /tmp/ceiling/ceiling.md /tmp/ceiling/ceiling.json "$OUT/" 2>/dev/null
  timeout 100 python3 -m benchmarks.cuda_ceiling --rounds 7 --no-warp --repeat 3 --out /tmp/ceiling7 2>&1 | tail -6
  cp /tmp/ceiling7/ceiling.md "$OUT/ceiling_philox7.md" 2>/dev/null
  ;;
endtoend)  # issue 19: the CLI against the kernel, each scene in its own process (5 files)
  timeout 260 python3 -m benchmarks endtoend --gpu --scenes ensemble --repeat-cli 2 --out /tmp/e2e_ens 2>&1 \
    | tee "$OUT/endtoend_ensemble.log" | tail -8
  cp /tmp/e2e_ens/endtoend.json "$OUT/endtoend_ensemble.json" 2>/dev/null
  timeout 300 python3 -m benchmarks endtoend --gpu --scenes observers --out /tmp/e2e_obs 2>&1 \
    | tee "$OUT/endtoend_observers.log" | tail -8
  cp /tmp/e2e_obs/endtoend.json "$OUT/endtoend_observers.json" 2>/dev/null
  ;;
premerge)  # issue 19: the device-side pre-merge and the prefetch thread: CUDA bits, then the per-batch fixed cost (3 files)
  tests 200 tests/backends/test_warp_premerge.py tests/runners/test_premerge_overlap.py | tee "$OUT/premerge_tests.txt"
  timeout 150 python3 -m benchmarks premerge --gpu --columns 32 --rows 256 --realisations 4194304 --batch 262144 \
    --out "$OUT/premerge_hist" 2>&1 | tail -14
  timeout 150 python3 -m benchmarks premerge --gpu --columns 32 --rows 256 --realisations 1048576 --batch 262144 \
    --profile --out "$OUT/premerge_profile" 2>&1 | tail -14
  ;;
tail)  # issue 17, part 3: the far tail of bounded q, 1.0e10 sites at depth for each of N = 2, 3 x q_max = 0.8, 0.7
  # (benchmarks/far_tail.py --size gpu, ~40-60 s on an H100; SIGTERM at 100 s writes the finished cases; 3 files + env.txt)
  timeout -k 10 100 python3 -m benchmarks.far_tail --size gpu --out "$OUT/far_tail" 2>&1 | grep -v "^Module\|^Warp"
  cat "$OUT/far_tail/far_tail.md" 2>/dev/null | head -40
  ;;
s7a)  # seventh session, first call (with part 3): issue 14's old/new Warp auto rates (q-model and tensorial,
  # narrow32 and narrow), then issue 15's 2+1-D rates (q3d and tensorial3d on 64 x 1024^3 and 1024 x 256^2 x 1024
  # layers, Warp, Taichi and the JAX peers), then `grainstress run q3d` at 1024^3 x 64 on CUDA; each lands in $OUT
  old_new_rates
  timeout 240 python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --models q3d,tensorial3d \
    --backends warp,taichi,peers --out /tmp/k3d 2>&1 | grep "G/s\|rror" | tee "$OUT/kernels3d.txt"
  cp /tmp/k3d/kernels.json "$OUT/kernels3d.json" 2>/dev/null
  ( time timeout 100 python3 -m grainstress run q3d -o /tmp/q3d1024.h5 --overwrite --set silo.width=1024 \
      --set silo.height=1024 --set "observe.depths=[1,32,128,1024]" --set "observe.response.depths=[32,128,1024]" \
      --set ensemble.realisations=64 --set run.backend=warp --set run.device=cuda ) > "$OUT/q3d1024.txt" 2>&1
  tail -6 "$OUT/q3d1024.txt"
  ;;
s7b)  # seventh session: the CUDA equivalence suites of every model (2D and 2+1-D, Warp and Taichi), then issue 17
  # part 3 (the far tail, 1e10 sites) and part 1 (the restart table at --size gpu, reading cic, resumable)
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 290 python3 -m pytest -q -p no:cacheprovider \
    $CUDA_SUITES -k "not cpu_layout" > "$OUT/cuda_tests.txt" 2>&1
  tail -25 "$OUT/cuda_tests.txt"
  timeout -k 10 100 python3 -m benchmarks.far_tail --size gpu --out "$OUT/far_tail" 2>&1 | grep -v "^Module\|^Warp" | tail -20
  timeout -k 10 150 python3 -m benchmarks.characteristics "$OUT/restart_table.jsonl" --table --size gpu \
    --readings cic 2>&1 | tail -20
  ;;
s7c)  # seventh session: issue 19's pre-merge bits and per-batch cost, the CLI against the kernel, the CUDA C++ ceiling
  premerge_cli_ceiling 110 90 200 170
  ;;
s7d)  # issue 17, part 2: the simulated extra width of the cone at depth (D_R of eq. ctes2), Warp CUDA float32,
  # W = 2048, M = 64, depths to 1281, 65536 realisations (benchmarks/cone_width.py --size gpu; 2 files)
  timeout 400 python3 -m benchmarks.cone_width --size gpu --out "$OUT/cone_width" 2>&1 | grep -v "^Module\|^Warp" | tail -12
  ;;
s8a)  # eighth session, with part 2 (one call, every result in $OUT as it is made): issue 14's old/new Warp auto
  # rates; issue 15's 2+1-D rates (Warp, Taichi, the JAX peer); issue 19's Taichi q-model on the narrow shapes,
  # reg (auto on CUDA) and sweep, beside Warp auto in the same process
  old_new_rates
  timeout 200 python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --models q3d,tensorial3d \
    --backends warp,taichi,peers --out /tmp/k3d 2>&1 | grep "G/s\|rror" | tee "$OUT/kernels3d.txt"
  cp /tmp/k3d/kernels.json "$OUT/kernels3d.json" 2>/dev/null
  timeout 150 python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --models q --backends warp,taichi \
    --schemes none --shapes narrow32,narrow --out /tmp/kti 2>&1 | grep "G/s\|rror" | tee "$OUT/taichi_q.txt"
  cp /tmp/kti/kernels.json "$OUT/taichi_q.json" 2>/dev/null
  ;;
s8b)  # eighth session: the CUDA equivalence suites of every model (2D and 2+1-D, Warp and Taichi, the Taichi
  # q-model's reg design included), then `grainstress run q3d` at 1024^3 x 64 on CUDA
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 400 python3 -m pytest -q -p no:cacheprovider \
    $CUDA_SUITES -k "not cpu_layout" > "$OUT/cuda_tests.txt" 2>&1
  tail -25 "$OUT/cuda_tests.txt"
  ( time timeout 120 python3 -m grainstress run q3d -o /tmp/q3d1024.h5 --overwrite --set silo.width=1024 \
      --set silo.height=1024 --set "observe.depths=[1,32,128,1024]" --set "observe.response.depths=[32,128,1024]" \
      --set ensemble.realisations=64 --set run.backend=warp --set run.device=cuda ) > "$OUT/q3d1024.txt" 2>&1
  tail -6 "$OUT/q3d1024.txt"
  ;;
cudataichi)  # the Taichi CUDA suites, each in its own child process and file (s8b ran out of time in them:
  # every Taichi kernel compiles in the call; the q-model's reg design is the slowest to compile)
  for spec in tests/models/q/test_taichi_cuda.py:270 tests/models/tensorial/test_taichi_equivalence.py:160 \
              tests/models/test_3d_taichi_cuda.py:120; do
    f=${spec%%:*}; n=$(basename "$f" .py)
    timeout "${spec##*:}" python3 -m pytest -q -p no:cacheprovider -rs "$f" > "$OUT/$n.txt" 2>&1
    echo "$f: $(tail -1 "$OUT/$n.txt")"
  done
  ;;
s9b)  # issue 15: where the 2+1-D q-model's time goes (q3d probe), then the 2+1-D tensorial rates with the JAX peer
  timeout 330 python3 -m benchmarks.q3d_probe --size gpu --out "$OUT/q3d_probe" 2>&1 | grep "G/s\|rror"
  timeout 200 python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --models tensorial3d \
    --backends warp,taichi,peers --out /tmp/kt3d 2>&1 | grep "G/s\|rror" | tee "$OUT/kernels_t3d.txt"
  cp /tmp/kt3d/kernels.json "$OUT/kernels_t3d.json" 2>/dev/null
  ;;
s9c)  # issue 17, parts 3 and 1: the far tail (1e10 sites at depth) and the restart table at --size gpu
  timeout -k 10 100 python3 -m benchmarks.far_tail --size gpu --out "$OUT/far_tail" 2>&1 | grep -v "^Module\|^Warp" | tail -20
  timeout -k 10 400 python3 -m benchmarks.characteristics "$OUT/restart_table.jsonl" --table --size gpu \
    --readings cic 2>&1 | tail -20
  ;;
s10)  # ninth session's last call: issue 14's old/new Warp rates on the wide shape (q-model, tensorial; carry
  # .baseline with new.tar.gz of the commit measured), the q3d CUDA equivalence at the narrow default strips,
  # and issue 15's q3d rates with them beside the JAX peer
  old_new_rates wide 130
  tests 60 tests/models/q3d/test_warp_equivalence.py | tee "$OUT/q3d_equiv.txt"
  timeout 130 python3 -m benchmarks kernels --size gpu --repeat 3 --devices cuda --models q3d \
    --backends warp,peers --out /tmp/kq3d 2>&1 | grep "G/s\|rror" | tee "$OUT/kernels_q3d.txt"
  cp /tmp/kq3d/kernels.json "$OUT/kernels_q3d.json" 2>/dev/null
  ;;
full17)  # issue 17's tests at --full size on the GPU, parts 1, 3, 4: the far tail (1e10 sites), the restart
  # statements (256a x 128), and the report's figures restarts (256 x 1600a x 512), tail (gpu size) and notension
  # (W = 1000 x 256) with their tests (tests/test_report.py --figures)
  timeout 200 python3 -m pytest -q -p no:cacheprovider --full -m "slow or not slow" -rs \
    tests/validation/test_bounded_q_far_tail.py tests/models/characteristics/test_restart_statements.py 2>&1 \
    | tail -8 | tee "$OUT/full17_tests.txt"
  timeout 350 python3 -m pytest -q -p no:cacheprovider --full -m "slow or not slow" tests/test_report.py \
    tests/models/characteristics/test_restart_figure.py --figures tail,notension --durations=5 2>&1 | tail -12 \
    | tee "$OUT/full17_report.txt"
  ;;
full17b)  # issue 17, part 2, at --full size: the cone width test at the gpu size (W = 2048, M = 64, 65536
  # realisations: the s7d run, asserted), then figure coeff1 at full size with its tests
  timeout 330 python3 -m pytest -q -p no:cacheprovider --full tests/models/tensorial/test_band_noise.py -k cone_width \
    --durations=3 2>&1 | tail -6 | tee "$OUT/full17b_cone.txt"
  timeout 250 python3 -m pytest -q -p no:cacheprovider --full tests/test_report.py --figures coeff1 --durations=3 \
    2>&1 | tail -8 | tee "$OUT/full17b_report.txt"
  ;;
charprof)  # issue 17.1/19: where a characteristics generation's ~2.3 ms go at the restart table's gpu size
  # (1024 wide, 2048 realisations, float64; 4000 generations): host profile, then nsys's kernel table if present
  args="--time --backend warp --device cuda --width 1024 --realisations 2048 --batch 2048 --height 4000 --delta 0.1 --restart-depth 10"
  timeout 150 python3 -m cProfile -s tottime -m benchmarks.characteristics /tmp/x $args 2>&1 | grep -v "^Module" | head -40 > "$OUT/charprof.txt"
  nsys=$(command -v nsys || ls /opt/nvidia/nsight-systems/*/bin/nsys /usr/local/cuda/bin/nsys 2>/dev/null | head -1)
  if [ -n "$nsys" ]; then
    timeout 200 "$nsys" profile --stats=true -o /tmp/charprof python3 -m benchmarks.characteristics /tmp/x $args 2>&1 \
      | grep -A25 "cuda_gpu_kern_sum\|CUDA Kernel Statistics" | head -40 > "$OUT/charprof_nsys.txt"
  else echo "no nsys" > "$OUT/charprof_nsys.txt"; fi
  head -12 "$OUT/charprof.txt"; head -20 "$OUT/charprof_nsys.txt"
  ;;
restart)  # issue 17, part 1, resumable over calls: the restart table at --size gpu (1024a wide, 10^4 a, 2048
  # realisations, ~47 s a case on an H100).  Starts from the committed benchmarks/results/gpu-restart-table.jsonl,
  # so finished cases are skipped; copy $OUT/restart_table.jsonl back over it after each call.
  # READINGS / DELTAS / TDS choose the cases (default: the two readings that settle on the CPU, Δ = 0.1 first)
  cp benchmarks/results/gpu-restart-table.jsonl "$OUT/restart_table.jsonl" 2>/dev/null
  timeout -k 10 "${LIMIT:-540}" python3 -m benchmarks.characteristics "$OUT/restart_table.jsonl" --table --size gpu \
    --readings "${READINGS:-cic_staggered/reset,cic/reset}" --deltas "${DELTAS:-0.1,0.05,0.2}" \
    --restart-depths "${TDS:-1,2,5,10,20,50}" 2>&1 | tail -20
  ;;
t10a)  # tenth session, with part 2: issue 19's pre-merge (CUDA bits, the level-parallel merge's per-batch cost),
  # the CLI against the kernel (4e6 x 32 x 1024 with a histogram), the CUDA C++ ceiling (s7c, shorter limits)
  premerge_cli_ceiling 110 80 180 160
  ;;
t10c)  # tenth session: the CUDA suites of the kernels changed since the last device call (the spacings sampler,
  # the characteristics loops and host merge), Taichi's code beside Warp's (benchmarks/taichi_gap.py: rates,
  # ptxas registers/spills, SASS mix; Nsight Compute on both sweep kernels), the q3d families at the new strips
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 150 python3 -m pytest -q -p no:cacheprovider \
    tests/models/q3d/test_spacings_sampler.py tests/models/characteristics/test_warp_matches_numpy.py 2>&1 \
    | tail -6 | tee "$OUT/suites.txt"
  timeout 130 python3 -m benchmarks.taichi_gap --out /tmp/tgap 2>&1 | tail -12
  cp /tmp/tgap/taichi_gap.md "$OUT/" 2>/dev/null; tar -C /tmp/tgap -czf "$OUT/taichi_gap.tgz" . 2>/dev/null
  for be in taichi warp; do
    ncu_launches 90 "$OUT/ncu_$be.txt" sweep 1 2 \
      python3 -m benchmarks.taichi_gap --out /tmp/tgap_$be --backends $be --silos 32768 --repeat 1
    grep -E "Registers Per|Achieved Occupancy|Compute \(SM\) Th|Memory Th|Issue Slots Busy|Executed Ipc A|Duration|Grid Size" \
      "$OUT/ncu_$be.txt" | head -16
  done
  timeout 130 python3 -m benchmarks.q3d_probe --size gpu --families-only --out "$OUT/q3d_probe" 2>&1 | grep "G/s\|rror"
  ;;
t11a)  # eleventh session, with part 2: issue 17.2's cone width at the gpu size, timed first on 1/16 of its
  # realisations (32 groups of 128: one sub-ensemble's cost, kernels compiled), then whole if the time allows;
  # then Taichi's reg design profiled as t10c profiled its sweep (issue 19)
  timeout 150 python3 -m benchmarks.cone_width --size gpu --realisations 4096 --out "$OUT/cone_width_4096" 2>&1 \
    | grep -v "^Module\|^Warp" | tail -8
  GRAINSTRESS_TAICHI_DESIGN=reg timeout 200 python3 -m benchmarks.taichi_gap --out /tmp/tgap_reg 2>&1 | tail -6
  cp /tmp/tgap_reg/taichi_gap.md "$OUT/taichi_gap_reg.md" 2>/dev/null
  tar -C /tmp/tgap_reg -czf "$OUT/taichi_gap_reg.tgz" taichi taichi_gap.json 2>/dev/null
  GRAINSTRESS_TAICHI_DESIGN=reg ncu_launches 120 "$OUT/ncu_taichi_reg.txt" sweep 1 2 \
    python3 -m benchmarks.taichi_gap --out /tmp/tgap_reg_ncu --backends taichi --silos 32768 --repeat 1
  grep -E "Registers Per|Achieved Occupancy|Issue Slots Busy|Executed Instructions  |Duration|Grid Size" \
    "$OUT/ncu_taichi_reg.txt" | head -12
  ;;
t11b)  # eleventh session, issue 15: the q3d CUDA equivalence (with the new prefetch variant), the families plain and
  # prefetching at the new strips (q3d_probe --families-only), Nsight Compute on one row launch (fixed, uniform; f32)
  tests 110 tests/models/q3d/test_warp_equivalence.py | tee "$OUT/q3d_suite.txt"
  timeout 170 python3 -m benchmarks.q3d_probe --size gpu --families-only --out "$OUT/q3d_probe" 2>&1 | grep "G/s\|rror"
  for fam in fixed uniform; do
    NCU_SECTIONS="$NCU_DEFAULT MemoryWorkloadAnalysis" ncu_launches 80 "$OUT/ncu_q3d_$fam.txt" row 4 1 \
      python3 -m benchmarks.q3d_probe --size gpu --families-only --only-family $fam --no-prefetch \
      --precisions float32 --repeat 1 --out /tmp/q3n_$fam
    grep -E "Registers Per|Achieved Occupancy|DRAM Throughput|L1/TEX Hit|L2 Hit|Issue Slots Busy|Duration" \
      "$OUT/ncu_q3d_$fam.txt" | head -10
  done
  ;;
t11d)  # eleventh session, issue 19: the wide f32 shape on this card (4 x 2^22 x 512, target 400 G/s), then the CLI
  # against the kernel with and without its figure, both scenes
  bench 100 wide_q --models q --shapes wide --backends warp --schemes none
  timeout 440 python3 -m benchmarks endtoend --gpu --out /tmp/e2e 2>&1 | tee "$OUT/endtoend.log" | tail -8
  cp /tmp/e2e/endtoend.json "$OUT/endtoend.json" 2>/dev/null
  ;;
t11c)  # eleventh session: issue 17's report figures at --full on the GPU (restarts with its tests, tail and
  # notension; parts 1, 3, 4; the far tail and restart-statement tests passed in the tenth session), then coeff1
  timeout 330 python3 -m pytest -q -p no:cacheprovider --full -m "slow or not slow" tests/test_report.py \
    tests/models/characteristics/test_restart_figure.py --figures tail,notension --durations=6 2>&1 | tail -12 \
    | tee "$OUT/full17_report.txt"
  timeout 240 python3 -m pytest -q -p no:cacheprovider --full tests/test_report.py --figures coeff1 --durations=3 \
    2>&1 | tail -8 | tee "$OUT/full17b_report.txt"
  ;;
t11e)  # issue 19's rooflines: Nsight Compute on one launch of each Warp kernel (q REG, SWEEP, TILE medium and wide,
  # tensorial REG and SWEEP, the characteristics step; benchmarks/roofline.py), then their table (3 files)
  mkdir -p /tmp/rf
  # CASES=q-reg,q-tile,... runs a subset (default: every case), NCU_LIMIT seconds each (default 75)
  python3 -m benchmarks.roofline --list | while read -r case rx skip; do
    [ -n "${CASES:-}" ] && [[ ",$CASES," != *",$case,"* ]] && continue
    NCU_SECTIONS="SpeedOfLight ComputeWorkloadAnalysis Occupancy LaunchStats" \
      ncu_launches "${NCU_LIMIT:-75}" "/tmp/rf/ncu_$case.txt" "$rx" "$skip" 1 python3 -m benchmarks.roofline --case "$case"
  done
  python3 -m benchmarks.roofline --summarise /tmp/rf
  cp /tmp/rf/roofline.md "$OUT/"; tar -C /tmp/rf -czf "$OUT/ncu_roofline.tgz" .
  ;;
t11f)  # eleventh session, issue 17.2: the band field cached over each block of rows (tensorial Warp); its CUDA
  # suite, the cone width's wall time from 1/16 of it, then the cone width test at --full (gpu size, prints its table)
  tests 150 tests/models/tensorial/test_band_noise_warp.py | tee "$OUT/band_cuda.txt"
  timeout 90 python3 -m benchmarks.cone_width --size gpu --estimate 2>&1 | grep "sub-ensemble" | tee "$OUT/cone_estimate.txt"
  timeout "${CONE_LIMIT:-420}" python3 -m pytest -q -s -p no:cacheprovider --full tests/models/tensorial/test_band_noise.py \
    -k cone_width --durations=3 2>&1 | grep -v "^Module\|^Warp" | tail -30 | tee "$OUT/full17b_cone.txt"
  ;;
t12x)  # twelfth session, with the Taichi chunk: Taichi's reg design against Warp after the lo32 Philox change
  # (taichi_gap, narrow f32; formulae/philox.py: the low word multiplied in 32 bits on CUDA, whose bits the CPU
  # test tests/backends/test_taichi_lo32_cuda_form.py checks), then the q-model Taichi CUDA suite
  GRAINSTRESS_TAICHI_DESIGN=reg timeout 120 python3 -m benchmarks.taichi_gap --out /tmp/tg_reg 2>&1 | grep "G site"
  cp /tmp/tg_reg/taichi_gap.md "$OUT/taichi_gap_reg.md" 2>/dev/null
  GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout "${SUITE_LIMIT:-130}" python3 -m pytest -q -p no:cacheprovider -x \
    tests/models/q/test_taichi_cuda.py 2>&1 | tail -3 | tee "$OUT/taichi_cuda_q.txt"
  ;;
t12a)  # issue 19 (Warp only: runs from the second staging call): the every-observer scene's CLI with the threaded,
  # copy-once writer and the samples' slice (the ensemble scene was measured in t11d and did not change); the TILE
  # rows per launch on the medium and wide shapes (benchmarks/tile_rows.py; the same bits for any T); what each
  # observer costs in one batch, phase by phase (outflow now compiled for the parents next to a side only); the
  # response's register spill (TILE, 32 columns, T = 15) against T = 7 and ROWS at 32 columns (the same bits)
  timeout 110 python3 -m benchmarks.tile_rows --device cuda --shapes wide,medium --rows 15,7 --out "$OUT/tile_rows" \
    2>&1 | grep "G site\|rror"
  timeout 150 python3 -m benchmarks endtoend --gpu --scenes observers --no-cold --out /tmp/e2e 2>&1 \
    | tee "$OUT/endtoend.log" | tail -4
  cp /tmp/e2e/endtoend.json "$OUT/endtoend.json" 2>/dev/null
  timeout 80 python3 -m benchmarks.observer_costs --device cuda --shape 4096,1024,1024 --phases \
    --only none,profile,response,outflow,every --out "$OUT/oc" 2>&1 | grep -v "^Module\|^Warp"
  for v in "--tile-rows 7" "--scheme rows --rows-strip-calls 8"; do
    echo "== $v"
    timeout 35 python3 -m benchmarks.observer_costs --device cuda --shape 4096,1024,1024 $v --only none,response \
      2>&1 | grep -v "^Module\|^Warp"
  done | tee "$OUT/oc_variants.txt"
  ;;
t12y)  # the other Taichi CUDA suites (tensorial, 2+1-D) after lo32, then rooflines of CASES (t11e) if time is left
  for f in tests/models/tensorial/test_taichi_equivalence.py tests/models/test_3d_taichi_cuda.py; do
    GRAINSTRESS_WARP_TEST_DEVICE=cuda timeout 125 python3 -m pytest -q -p no:cacheprovider -x "$f" 2>&1 | tail -3
  done | tee "$OUT/taichi_cuda.txt"
  ;;
q3dprobe)  # issue 15: where the 2+1-D q-model's Warp time goes (q families: what the draws cost; strip and
  # segment: the thread geometry), 64 x 1024^2 x 256, f32 and f64 (benchmarks/q3d_probe.py; 2 files)
  timeout 500 python3 -m benchmarks.q3d_probe --size gpu --out "$OUT/q3d_probe" 2>&1 | grep "G/s\|rror"
  ;;
*)
  echo "gpu_run.sh: unknown phase $what (probe | probe2 | t4 | t4b | final4 | q3 | cudatests | i7 | i6 | kernels | kernels2 | layout | cuda14 | ceiling | endtoend | tail | s7a | s7b | s7c | s7d | s8a | s8b | q3dprobe | cudataichi | s9b | s9c | s10 | restart | charprof | full17 | full17b | t10a | t10c | t11a | t11b | t11c | t11d | t11e | t11f | t12a | t12x | t12y)"; exit 2 ;;
esac
