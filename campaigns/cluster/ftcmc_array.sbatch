#!/bin/bash
# One shard of an ftcmc campaign per Slurm array task. Copy this file, set the #SBATCH lines for
# your cluster, and submit it with its merge job:
#
#   export FTCMC_CAMPAIGN=paper_robustness FTCMC_SHARDS=16 FTCMC_OUT_DIR=$PWD/shards
#   jid=$(sbatch --parsable --array=0-15 --export=ALL ftcmc_array.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL ftcmc_merge.sbatch
#
# The array must be numbered 0..FTCMC_SHARDS-1: --shard auto/N takes the absolute task id, so that a
# single index resubmitted later (sbatch --array=5 ...) flies the same runs. Every task runs with
# --resume: one that ran before (preempted, timed out, resubmitted) continues where it stopped,
# and one that completed is left as it is.
#SBATCH --job-name=ftcmc-shard
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=ftcmc-shard-%A_%a.out
set -euo pipefail
FTCMC=${FTCMC:-ftcmc}
: "${FTCMC_CAMPAIGN:?set FTCMC_CAMPAIGN to a campaign file or a shipped name}"
: "${FTCMC_SHARDS:?set FTCMC_SHARDS to the number of array tasks}"
OUT_DIR=${FTCMC_OUT_DIR:-$PWD/shards}
mkdir -p "$OUT_DIR"
# shellcheck disable=SC2086  # FTCMC_ARGS holds further options, word by word
exec "$FTCMC" campaign "$FTCMC_CAMPAIGN" --shard "auto/$FTCMC_SHARDS" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$OUT_DIR/shard-{shard}.h5" --resume --quiet ${FTCMC_ARGS:-}
