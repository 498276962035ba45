#!/usr/bin/env bash
# Device check on a lent datacenter GPU (see the project's GPU-CHECK notes): prints the
# adapter, runs `raps bench --backend gpu` and the GPU-vs-CPU equivalence on a large batch,
# and writes the figures to $OUT/gpu-check.txt.
#
# Prepare here first (once): download the Vulkan loader packages into .gl/ and build
# target/release/raps; then run this with carry [".gl", "target/release/raps"].
set -uo pipefail
out="${OUT:-/tmp}/gpu-check.txt"
exec > >(tee "$out") 2>&1
for f in .gl/*.deb; do dpkg -x "$f" /; done
ldconfig
raps=./target/release/raps
if ! RAPS_REQUIRE_GPU=1 $raps bench --backend gpu --gpu-designs 4096 --repeat 1 >/dev/null 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv || true
echo "== raps bench (general day)"
RAPS_REQUIRE_GPU=1 $raps bench --backend auto --cycle general --cpu-designs 8192 --gpu-designs 1048576 --repeat 3
echo "== one million designs over general: GPU sweep vs CPU sweep of the same grid"
time RAPS_REQUIRE_GPU=1 $raps sweep --backend gpu --cycle general --soc-step 0.005 --banks-max 20 --top 3 --chunk 262144
time $raps sweep --backend cpu --cycle general --soc-step 0.005 --banks-max 20 --top 3
echo "== the full case study on the GPU (target < 10 s)"
time RAPS_REQUIRE_GPU=1 $raps study --backend gpu --full --out "${OUT:-/tmp}/study-gpu"
