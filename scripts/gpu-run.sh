#!/usr/bin/env bash
# The real-GPU run of issue 9 (item 6), in one go: build, calibrate the GPU, then run VFC,
# CHC and CHC++ over the city street walkthrough on wgpu (real timings) and on the
# simulator with the calibrated profile. Results go to $OUT (default out/gpu):
# profile.toml, cull/summary.json, cull/frames.csv, cull/fidelity.json, cull/sim/, charts.
# A few minutes on a machine with a GPU; pick the adapter with VISLAB_ADAPTER=NAME.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${OUT:-out/gpu}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
mkdir -p "$OUT"
cargo build --release
./target/release/vislab calibrate --backend wgpu --name gpu --out "$OUT/profile.toml" | tee "$OUT/calibrate.txt"
./target/release/vislab cull --scene city --path street --frames 300 --width 1024 --height 768 \
  --algorithms vfc,chc,chcpp --backend wgpu --profile "$OUT/profile.toml" --out "$OUT/cull" --force \
  | tee "$OUT/cull.txt"
