#!/usr/bin/env bash
# GPU-machine side of ../shared/gpu/pack, keeping the chunks outside the working tree.
# (On the lent machine a carried .gpu/partK does not survive the next call's tree sync, so each call
# copies its chunk to /tmp/grainstress-gpu, which lives as long as the warm machine.)
# Usage: bash benchmarks/gpu_stage.sh K N [COMMAND...]   (K = 0: no chunk in this call)
set -euo pipefail
k=$1; n=$2; shift 2
keep=/tmp/grainstress-gpu
mkdir -p "$keep"
if [ "$k" -gt 0 ] && [ -f ".gpu/part$k/chunk" ]; then cp ".gpu/part$k/chunk" "$keep/part$k"; fi
if [ ! -f "$keep/site/.done" ]; then
  have=0
  for i in $(seq 1 "$n"); do [ -f "$keep/part$i" ] && have=$((have + 1)); done
  if [ "$have" -lt "$n" ]; then echo "stage: $have of $n chunks on this machine"; exit 0; fi
  mkdir -p "$keep/site"
  for i in $(seq 1 "$n"); do cat "$keep/part$i"; done | xz -d | tar -C "$keep/site" -xf -
  touch "$keep/site/.done"
  echo "stage: packages unpacked into $keep/site"
fi
export PYTHONPATH="$keep/site:$PWD${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1
if [ $# -gt 0 ]; then exec "$@"; fi
