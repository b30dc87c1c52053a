#!/usr/bin/env bash
# cmake --install into a scratch prefix, then: the installed CLI finds its data relative to itself
# (not the source or build tree), a separate project builds against find_package(ftcmc), and the
# out-of-tree control law of examples/custom_controller builds against it and flies smoke.
set -euo pipefail
build=$1
consumer=$2
example=$3
work=$(mktemp -d)
trap '[ -n "${KEEP:-}" ] || rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
env -u FTCMC_DATA_DIR "$work/prefix/bin/ftcmc" trim --aircraft aerosonde_mavsim --airspeed 25 --json > "$work/trim.json"
grep -q '"delta_t"' "$work/trim.json"
test -f "$work/prefix/share/ftcmc/reference/icing_kprime_twin_otter.csv"
test -f "$work/prefix/share/ftcmc/analysis/plot_timeseries.py"
# The installed scripts run from where they are installed (their shared loader beside them).
env -u FTCMC_DATA_DIR "$work/prefix/bin/ftcmc" simulate --trim-airspeed 25 --relative-inputs \
  --inputs "$work/prefix/share/ftcmc/inputs/doublet.csv" --duration 2 --out "$work/ol.h5" 2> /dev/null
/usr/bin/python3 "$work/prefix/share/ftcmc/analysis/plot_timeseries.py" "$work/ol.h5" --out "$work/ol.png" > /dev/null
test -s "$work/ol.png"
cmake -S "$consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/cfg.log"
cmake --build "$work/consumer" -j2 > "$work/build.log"
env -u FTCMC_DATA_DIR FTCMC_DATA_DIR="$work/prefix/share/ftcmc" "$work/consumer/consumer" "$work/prefix/share/ftcmc/aircraft/aerosonde.ini"

# The out-of-tree law: its own executable is the whole CLI with "pd" registered.
cmake -S "$example" -B "$work/pd" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/pd_cfg.log"
cmake --build "$work/pd" -j2 > "$work/pd_build.log"
pd() { env -u FTCMC_DATA_DIR FTCMC_DATA_DIR="$work/prefix/share/ftcmc" "$work/pd/ftcmc_pd" "$@"; }
pd controllers | grep -q '^pd '
pd campaign smoke --set campaign.variants=pd,ndi_rbf_ndo --threads 2 --out "$work/pd.h5" --quiet
pd summary "$work/pd.h5" > "$work/pd_summary.txt"
grep -q '^pd ' "$work/pd_summary.txt"
grep -q 'pd.*ndi_rbf_ndo' "$work/pd_summary.txt"   # the paired comparison on the same runs
pd replay "$work/pd.h5" --run 3 --variant pd --out "$work/pd_run3.h5" > /dev/null   # bit-identical or exit 1
pd campaign smoke --set campaign.variants=pd --shard 0/2 --threads 2 --out "$work/pds{shard}.h5" --quiet
pd campaign smoke --set campaign.variants=pd --shard 1/2 --threads 2 --out "$work/pds{shard}.h5" --quiet
pd merge --out "$work/pd_merged.h5" "$work/pds0.h5" "$work/pds1.h5" --quiet
pd falsify smoke --set campaign.variants=pd --variant pd --budget 6 --threads 2 --out "$work/pd_falsify.h5" --quiet
pd rare smoke --set campaign.variants=pd --variant pd --method subset --samples-per-level 20 --max-levels 2 --threads 2 --out "$work/pd_rare.h5" --quiet
pd rare smoke --set campaign.variants=pd --variant pd --method ce --samples-per-level 20 --max-levels 2 --threads 2 --out "$work/pd_ce.h5" --quiet
pd bench --variant pd --runs 8 --threads 2 > "$work/pd_bench.txt"
grep -q 'law update' "$work/pd_bench.txt"
# Its settings are checked with file, line and key; the stock CLI does not know the law.
set +e
pd simulate paper --set pd.kp=-1 --out "$work/bad.h5" 2> "$work/bad.err"; rc=$?
"$work/prefix/bin/ftcmc" replay "$work/pd.h5" --run 3 --variant pd --out "$work/stock.h5" 2> "$work/stock.err"; rc2=$?
set -e
test "$rc" = 2 && grep -q "pd.kp" "$work/bad.err" && test ! -e "$work/bad.h5"
test "$rc2" = 2 && grep -q "pd" "$work/stock.err" && test ! -e "$work/stock.h5"
cat "$work/pd_bench.txt"
echo "install check passed"

# The Python package, installed beside the library: importable from the prefix's dist-packages, finding
# the installed data from its own location.
pydir=$(ls -d "$work"/prefix/lib/python3*/dist-packages)
test -f "$pydir/ftcmc/files.py"
if ls "$pydir"/ftcmc/_ftcmc*.so > /dev/null 2>&1; then
  grep -q "Python package ftcmc: $work/prefix/lib/python3" "$work/install.log"
  (cd "$work" && env -u FTCMC_DATA_DIR PYTHONPATH="$pydir" /usr/bin/python3 -c '
import ftcmc
r = ftcmc.simulate("paper", variant="ndi", history=False)
assert r.scenario.startswith(ftcmc._find_data_dir()) and "/prefix/share/ftcmc" in r.scenario, r.scenario
print(r.status)')
fi
