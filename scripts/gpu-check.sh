#!/usr/bin/env bash
# Device check on a lent datacenter GPU, in one short call (see the project's GPU-CHECK
# notes). Prints the adapter and its features, then:
#   1. `raps bench --backend gpu`: float32 and float64 kernels (float64 where the adapter
#      has SHADER_F64), end to end and kernel only, the breakdown (host preparation,
#      upload, kernel, readback, finishing; GPU timestamps where supported), the host path
#      per design before and after the cache, which precision `auto` picks, and the
#      GPU-vs-CPU comparison on a large batch of the general day and on a multi-case batch
#      of (vehicle, day) pairs (`--gpu-check`);
#   2. one million designs over `general` (1,054,704: the README's grid), GPU sweep timed
#      end to end, and the CPU sweep of the same grid for reference;
#   3. `raps fleet bench` on the GPU: 100 and 1000 vehicles x 20 days x 10,000 designs;
#   4. the full case study on the GPU.
# Everything is written to $OUT/gpu-check.txt as well.
#
# Prepare here first (once): download the Vulkan loader packages into .gl/ and build
# target/release/raps; then run this with carry [".gl", "target/release/raps"].
# It runs on any Vulkan adapter, lavapipe included; GPU_CHECK_QUICK=1 shrinks every size
# for a trial run on a CPU driver (about 4 minutes on 2 cores).
# Expected on an H100: about 4 to 8 minutes (the 1000-vehicle fleet bench is cut at 300 s); run it
# with timeout_s 600 and nothing else in the call.
set -uo pipefail
out="${OUT:-/tmp}/gpu-check.txt"
mkdir -p "$(dirname "$out")"
exec > >(tee "$out") 2>&1
raps=./target/release/raps
started=$SECONDS

if [[ "${GPU_CHECK_QUICK:-0}" == 1 ]]; then
  designs=2048 check=1000 soc_step=0.05 repeat=1
else
  designs=1048576 check=262144 soc_step=0.005 repeat=3
fi

# Vulkan loaders: unpack the carried packages where no loader is installed.
if ! ldconfig -p | grep -q 'libvulkan\.so\.1'; then
  for f in .gl/*.deb; do [[ -e "$f" ]] && dpkg -x "$f" /; done
  ldconfig
fi

# The adapter: a hardware one, with NVIDIA's ICD named when none is found by default
# (a software adapter such as lavapipe alone counts as none on a lent machine).
probe() {
  RAPS_REQUIRE_GPU=1 $raps bench --backend gpu --cycle nycc --gpu-designs 64 --repeat 1 2>&1 |
    grep -m1 '^GPU adapter:'
}
adapter=$(probe)
if [[ -z "$adapter" || ( "$adapter" == *"Cpu)"* && "${GPU_CHECK_QUICK:-0}" != 1 ) ]]; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  export __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
  adapter=$(probe)
fi
echo "== adapter: ${adapter:-none found}"
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv 2>/dev/null || true
nproc
git log -1 --format='== commit %h %s' 2>/dev/null || true

echo "== raps bench --backend gpu (general day; f32 and f64; breakdown; GPU vs CPU on $check designs and $check fleet pairs)"
RAPS_REQUIRE_GPU=1 $raps bench --backend gpu --cycle general --gpu-designs "$designs" \
  --repeat "$repeat" --gpu-check "$check"

echo "== the CPU backend on the same day (16 cores there)"
$raps bench --backend cpu --cycle general --cpu-designs 16384 --repeat 2

echo "== one million designs over general: GPU sweep end to end (auto precision), then the CPU sweep"
time RAPS_REQUIRE_GPU=1 $raps sweep --backend gpu --cycle general --soc-step "$soc_step" \
  --battery-budget 6000 --top 3 --chunk 1048576
time timeout 300 $raps sweep --backend cpu --cycle general --soc-step "$soc_step" \
  --battery-budget 6000 --top 3 --chunk 65536

echo "== raps fleet bench on the GPU: a mid-size fleet for the rate, then 1000 vehicles x 20 days x 10000 designs (target < 5 min)"
if [[ "${GPU_CHECK_QUICK:-0}" == 1 ]]; then
  time timeout 300 env RAPS_REQUIRE_GPU=1 $raps fleet bench --backend gpu --vehicles 4 --days 2 --designs 200
else
  time timeout 120 env RAPS_REQUIRE_GPU=1 $raps fleet bench --backend gpu --vehicles 100 --days 20 --designs 10000
  time timeout 300 env RAPS_REQUIRE_GPU=1 $raps fleet bench --backend gpu --vehicles 1000 --days 20 --designs 10000
fi

if [[ "${GPU_CHECK_QUICK:-0}" != 1 ]]; then
  echo "== the full case study on the GPU (target < 10 s)"
  time timeout 300 env RAPS_REQUIRE_GPU=1 $raps study --backend gpu --full --out /tmp/raps-study-gpu
fi
echo "== gpu-check took $((SECONDS - started)) s"
