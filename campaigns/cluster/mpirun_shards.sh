#!/bin/bash
# One shard per MPI rank, without linking MPI: each rank reads its index and the count from the
# launcher's environment (OMPI_COMM_WORLD_RANK/SIZE, PMI_RANK/PMI_SIZE), then rank 0's merge runs
# after all of them.
#   bash mpirun_shards.sh CAMPAIGN RANKS OUT_DIR MERGED.h5 [more campaign options]
set -euo pipefail
FTCMC=${FTCMC:-ftcmc}
campaign=$1 ranks=$2 out_dir=$3 merged=$4
shift 4
mkdir -p "$out_dir"
mpirun -n "$ranks" "$FTCMC" campaign "$campaign" --shard auto --out "$out_dir/shard-{shard}.h5" --resume --quiet "$@"
"$FTCMC" merge --out "$merged" "$out_dir" --force --quiet
