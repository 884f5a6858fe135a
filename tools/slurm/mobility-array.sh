#!/usr/bin/env bash
# A trackride mobility study of a fleet on a Slurm cluster: one shard of the
# study's courses (every vehicle's) per task of a job array, then one merge
# job into the directory an unsharded `trackride mobility` writes.
#
#   tools/slurm/mobility-array.sh submit OUT N VEH.json... [-- MOBILITY OPTIONS...]
#       submits the array (N tasks: `trackride mobility VEH.json... OPTIONS
#       --shard K/N --out OUT/shard-K --resume`) and the merge, which starts
#       when every task has ended well (`trackride mobility-merge
#       OUT/shard-* --out OUT`). Resubmitting after a failure reruns only the
#       courses that are missing. sbatch's own options come from its
#       environment (SBATCH_PARTITION, SBATCH_TIMELIMIT, SBATCH_ACCOUNT...).
#   tools/slurm/mobility-array.sh shard OUT N VEH.json... [-- OPTIONS]   (an array task: K is SLURM_ARRAY_TASK_ID)
#   tools/slurm/mobility-array.sh merge OUT N VEH.json... [-- OPTIONS]   (the merge job)
#
# Example: two M113 variants over the default courses in 8 tasks,
#   tools/slurm/mobility-array.sh submit /scratch/fleet 8 vehicles/m113.json \
#     vehicles/m113_fielded.json -- --window-m 800
# TRACKRIDE names the program (default: trackride on PATH); each task uses
# SLURM_CPUS_PER_TASK threads (default 1). OUT and the vehicle and course
# files must be on a file system every node sees. The shard and merge modes
# need no Slurm, which is how the tests run them (tests/cli_mobility_fleet.sh).
#SBATCH --job-name=trackride-mobility
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
set -euo pipefail
usage() { echo "usage: $0 submit|shard|merge OUT N VEH.json... [-- MOBILITY OPTIONS...]" >&2; exit 2; }
[ $# -ge 4 ] || usage
mode=$1 out=$2 n=$3
shift 3
vehicles=() options=()
while [ $# -gt 0 ] && [ "$1" != -- ]; do vehicles+=("$1"); shift; done
[ $# -gt 0 ] && { shift; options=("$@"); }
[ ${#vehicles[@]} -ge 1 ] || usage
trackride=${TRACKRIDE:-trackride}
case "$n" in ''|*[!0-9]*) echo "$0: N must be a whole number, got '$n'" >&2; exit 2 ;; esac
case "$mode" in
  submit)
    mkdir -p "$out/slurm"
    self=$(realpath "$0")
    array=$(sbatch --parsable --array="1-$n" --output="$out/slurm/shard-%a.log" \
              "$self" shard "$out" "$n" "${vehicles[@]}" -- "${options[@]}")
    sbatch --parsable --dependency="afterok:${array%%;*}" --output="$out/slurm/merge.log" \
      "$self" merge "$out" "$n" "${vehicles[@]}" -- "${options[@]}"
    ;;
  shard)
    k=${SLURM_ARRAY_TASK_ID:?shard mode runs as a task of a job array (SLURM_ARRAY_TASK_ID)}
    # Exit 1 means some courses failed: their rows say why, and they are results.
    rc=0
    "$trackride" mobility "${vehicles[@]}" "${options[@]}" --shard "$k/$n" --out "$out/shard-$k" --resume \
      --jobs "${SLURM_CPUS_PER_TASK:-1}" || rc=$?
    [ "$rc" -le 1 ] || exit "$rc"
    ;;
  merge)
    shards=()
    for k in $(seq 1 "$n"); do shards+=("$out/shard-$k"); done
    rc=0
    "$trackride" mobility-merge "${shards[@]}" --out "$out" || rc=$?
    [ "$rc" -le 1 ] || exit "$rc"
    ;;
  *) usage ;;
esac
