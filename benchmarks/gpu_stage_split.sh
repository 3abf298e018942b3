#!/usr/bin/env bash
# GPU-machine side of a pack split by package: Warp with the pure-Python dependencies in two chunks (w1, w2),
# Taichi in one (t), so that the Warp phases run from the second call and Taichi's from the third.
# (The one-archive pack, benchmarks/gpu_stage.sh, needs all three of its chunks before anything runs.)
# Made on this side, from the wheels ../shared/gpu/pack downloads, as .gpu2/{w1,w2,t}/chunk (git-ignored):
#   site-w: warp-lang 1.19.0 (without examples, tests, warp-clang.so), dill, pydantic 2.13.4, pydantic-core 2.46.4,
#           annotated-types, typing-inspection, tomli-w, dask/distributed 2026.11.0, partd, locket, tblib, zict,
#           tornado; tar | xz -9, split -n 2 into w1, w2
#   site-t: taichi 1.7.4 (without c_api, examples, the .data dir); tar | xz -9 as t
# Calls: carry=[".gpu2/w1"] 'bash benchmarks/gpu_stage_split.sh w1', carry=[".gpu2/w2"]
#   'bash benchmarks/gpu_stage_split.sh w2 bash benchmarks/gpu_run.sh PHASE', carry=[".gpu2/t"]
#   'bash benchmarks/gpu_stage_split.sh t bash benchmarks/gpu_run.sh PHASE', later '... 0 bash ...'.
set -euo pipefail
part=$1; shift
keep=/tmp/grainstress-gpu2
mkdir -p "$keep/site"
if [ "$part" != 0 ] && [ -f ".gpu2/$part/chunk" ]; then cp ".gpu2/$part/chunk" "$keep/$part"; fi
if [ ! -f "$keep/site/.warp" ] && [ -f "$keep/w1" ] && [ -f "$keep/w2" ]; then
  cat "$keep/w1" "$keep/w2" | xz -d | tar -C "$keep/site" -xf - && touch "$keep/site/.warp"
  echo "stage: Warp and its dependencies unpacked"
fi
if [ ! -f "$keep/site/.taichi" ] && [ -f "$keep/t" ]; then
  xz -d < "$keep/t" | tar -C "$keep/site" -xf - && touch "$keep/site/.taichi"
  echo "stage: Taichi unpacked"
fi
[ -f "$keep/site/.warp" ] || { echo "stage: Warp's chunks not all here yet"; exit 0; }
export PYTHONPATH="$keep/site:$PWD${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1
if [ $# -gt 0 ]; then exec "$@"; fi
