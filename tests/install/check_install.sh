#!/usr/bin/env bash
# cmake --install into a scratch prefix, then: the installed CLI finds its data relative to itself
# (not the source or build tree), and a separate project builds against find_package(ftcmc).
set -euo pipefail
build=$1
consumer=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
env -u FTCMC_DATA_DIR "$work/prefix/bin/ftcmc" trim --aircraft aerosonde_mavsim --airspeed 25 --json > "$work/trim.json"
grep -q '"delta_t"' "$work/trim.json"
test -f "$work/prefix/share/ftcmc/reference/icing_kprime_twin_otter.csv"
test -f "$work/prefix/share/ftcmc/analysis/plot_timeseries.py"
cmake -S "$consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/cfg.log"
cmake --build "$work/consumer" -j2 > "$work/build.log"
env -u FTCMC_DATA_DIR FTCMC_DATA_DIR="$work/prefix/share/ftcmc" "$work/consumer/consumer" "$work/prefix/share/ftcmc/aircraft/aerosonde.ini"
echo "install check passed"
