#!/usr/bin/env bash
# Sweeps on Slurm as job arrays, merged and checked against a single run:
#   scripts/slurm-sweep.sh [OUT]      (default out/slurm; RAPS=path/to/raps, SHARDS=4)
# A grid sweep (`raps sweep`) and a fleet sweep (`raps fleet sweep`) are each cut into
# SHARDS shards, submitted as one `sbatch --array` job each (one array task per shard),
# waited for, merged (`raps merge`, `raps fleet merge`), and compared byte for byte with the
# same sweep run in one piece. tests/it/slurm.rs runs this script on a single-node cluster
# (scripts/slurm-local.sh); on a real cluster raise the grid and --threads.
set -euo pipefail
out=${1:-out/slurm}
raps=$(realpath "$(command -v "${RAPS:-raps}")")
n=${SHARDS:-4}
manifest=${MANIFEST:-fleets/example.toml}
# The CPU backend (float64) everywhere: shards and single runs must be bit-identical, which a
# GPU's float32 kernel on one side and the CPU on the other would not be.
grid="--bank EV12_8DA_A --soc-step 0.05 --backend cpu"
fleet_grid="--bank EV12_8DA_A --soc-step 0.1 --backend cpu"
if [[ -e $out ]]; then
  [[ -f $out/.slurm-sweep ]] || { echo "slurm-sweep.sh: $out exists and is not this script's" >&2; exit 2; }
  rm -rf "$out"
fi
mkdir -p "$out/sweep" "$out/fleet"
touch "$out/.slurm-sweep"
last=$((n - 1))

# Each task evaluates its shard; --wait returns once every task has ended (non-zero if any
# failed).
sbatch --wait --array=0-$last --job-name=raps-sweep --output="$out/sweep/%a.log" \
  --wrap "'$raps' sweep --cycle nycc $grid --threads 1 --shard \${SLURM_ARRAY_TASK_ID}/$n --out '$out/sweep/nycc.'\${SLURM_ARRAY_TASK_ID}.csv"
sbatch --wait --array=0-$last --job-name=raps-fleet --output="$out/fleet/%a.log" \
  --wrap "'$raps' fleet sweep '$manifest' $fleet_grid --threads 1 --shard \${SLURM_ARRAY_TASK_ID}/$n --out '$out/fleet/f.'\${SLURM_ARRAY_TASK_ID}.csv"

"$raps" merge --out "$out/nycc.csv" "$out"/sweep/nycc.*.csv
"$raps" fleet merge --out "$out/fleet.csv" "$out"/fleet/f.*.csv

# The same sweeps in one piece: the merges must be byte-identical to them.
"$raps" sweep --cycle nycc $grid --out "$out/nycc.single.csv" >/dev/null
"$raps" fleet sweep "$manifest" $fleet_grid --out "$out/fleet.single.csv" >/dev/null
cmp "$out/nycc.csv" "$out/nycc.single.csv"
cmp "$out/fleet.csv" "$out/fleet.single.csv"
echo "slurm-sweep: $n-task arrays merged; byte-identical to single runs ($(wc -l <"$out/nycc.csv") and $(wc -l <"$out/fleet.csv") lines)"
