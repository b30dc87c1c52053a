#!/usr/bin/env bash
# Runs every fuzz target of a -DFTCMC_FUZZ=ON build for a bounded time, from seed corpora of the
# shipped files. Fails (and keeps the crashing input in BUILD/fuzz-artifacts) on any crash, leak,
# sanitizer report, timeout or unexpected exception.
#   bash tests/fuzz/run_fuzzers.sh BUILD_DIR [SECONDS_PER_TARGET]
set -euo pipefail
build=$1
secs=${2:-30}
src=$(cd "$(dirname "$0")/../.." && pwd)
bin=$build/bin
work=$build/fuzz-work
art=$build/fuzz-artifacts
rm -rf "$work"
mkdir -p "$work" "$art"
export FTCMC_DATA_DIR=$build/share/ftcmc
mkdir -p "$work"/{ini,aircraft,scenario,campaign,journal,campaign_file,merge,shard_env,fmu,fmu-seed}
cp "$src"/campaigns/*.ini "$src"/campaigns/aircraft/*.ini "$src"/campaigns/scenarios/*.ini "$work/ini/"
cp "$src"/campaigns/aircraft/*.ini "$work/aircraft/"
cp "$src"/campaigns/scenarios/*.ini "$work/scenario/"
cp "$src"/campaigns/*.ini "$work/campaign/"
FTCMC_FUZZ_WRITE_SEEDS="$work/journal" "$bin/fuzz_journal"
for i in 1 2 3 4; do
  head -c $((i * 16)) /dev/urandom > "$work/campaign_file/random-$i"
  head -c $((i * 16)) /dev/urandom > "$work/merge/random-$i"
  head -c $((i * 16)) /dev/urandom > "$work/shard_env/random-$i"
done
# The test FMU's description, as text (first byte odd) and zipped (first byte even).
{ printf '\001'; cat "$src/tests/control/fmu/pd.xml"; } > "$work/fmu/description"
cp "$src/tests/control/fmu/pd.xml" "$work/fmu-seed/modelDescription.xml"
(cd "$work/fmu-seed" && cmake -E tar cf ../fmu-seed.zip --format=zip modelDescription.xml)
{ printf '\002'; cat "$work/fmu-seed.zip"; } > "$work/fmu/archive"
status=0
for t in ini aircraft scenario campaign journal campaign_file merge shard_env fmu; do
  echo "+ fuzz_$t for ${secs} s"
  if ! "$bin/fuzz_$t" "$work/$t" -max_total_time="$secs" -timeout=20 -rss_limit_mb=3072 -max_len=65536 \
       -artifact_prefix="$art/$t-" -print_final_stats=1 > "$work/$t.log" 2>&1; then
    echo "fuzz_$t FAILED; its log:"
    tail -n 60 "$work/$t.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "$work/$t.log" | tail -n 2
  fi
done
exit $status
