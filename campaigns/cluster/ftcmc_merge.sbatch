#!/bin/bash
# The merge job of an ftcmc shard array: submit it with --dependency=afterok:<array job id> (see
# ftcmc_array.sbatch). If a shard is missing or incomplete, merge fails with the missing run
# ranges and the array indices to submit again; submit those, then this job again.
#SBATCH --job-name=ftcmc-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --output=ftcmc-merge-%j.out
set -euo pipefail
FTCMC=${FTCMC:-ftcmc}
OUT_DIR=${FTCMC_OUT_DIR:-$PWD/shards}
MERGED=${FTCMC_MERGED:-$PWD/merged.h5}
"$FTCMC" merge --out "$MERGED" "$OUT_DIR" --force --quiet
"$FTCMC" summary "$MERGED"
