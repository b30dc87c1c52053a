#!/usr/bin/env python3
"""The shipped laws fly bit-identically to the recorded build: SHA-256 digests of every dataset of
the paper scenario (each of the paper's four variants) and of a 50-run paper_robustness campaign.
A run file of a law without an NDO no longer holds /ndo (its recorded digests are left unchecked).

The digests were first recorded with the build before the control laws moved behind control::Controller
(commit 20fa0f5, g++ 12.2, Release), recorded again when the loop's transcendental functions moved
from libm to ftcmc's own kernels (src/util/vmath.h; bench/README.md, "Vector math"), and when the
paper's law became one kernel for one lane and for SIMD lanes (src/control/paper_law_kernel.h;
bench/README.md, "The law in lanes"). Left out: provenance (attributes, wall_time), and the estimates
of a variant that makes none (they became NaN, where that build logged 0): its actuator estimates
without the RBF, its gyro estimates without the NDO. The estimates of the variants that make them
are digested, row by row in the campaign. Also left out: /runs/reason (the failure's text, reworded
since to name the axis and the time; status, t_fail and margins are digested) and the column
/runs/beyond_validity added since (tests/post/test_query.py checks it). The same for the metrics
recovered and time_outside (digests.ADDED_SINCE).

  paper_identity.py check            (FTCMC_CLI names the binary)
  paper_identity.py record DIR       (prints the digests of DIR/paper_<v>.h5 and DIR/c50.h5)
"""
import json, os, subprocess, sys, tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from digests import ADDED_SINCE, compare, digest  # noqa: E402

VARIANTS = ["ndi", "ndi_rbf", "ndi_ndo", "ndi_rbf_ndo"]
HERE = os.path.dirname(os.path.abspath(__file__))
DIGESTS = os.path.join(HERE, "paper_identity.json")


def estimate_kind(name):
    """'actuator' or 'gyro' for an estimate dataset, else None."""
    if "actuator_est" in name or "actuator_fault_est" in name:
        return "actuator"
    if "gyro_est" in name or "gyro_fault_est" in name:
        return "gyro"
    return None


def makes(variant, kind):
    return ("rbf" in variant) if kind == "actuator" else ("ndo" in variant)


def digests(path):
    """Every dataset's digest; an estimate only where its variant makes it."""
    out = {}
    with h5py.File(path, "r") as f:
        single = os.path.basename(path).startswith("paper_")
        variant = os.path.basename(path)[6:-3] if single else None
        names = [v.decode() if isinstance(v, bytes) else str(v) for v in f["summary/variants"][()]] if not single else []

        def rows_of(name):
            # The variant index of each row of a campaign dataset with an estimate.
            if name.startswith("runs/"):
                return f["runs/variant"][()]
            if name.startswith("timeseries/"):
                return f["timeseries/index_variant"][()]
            return np.arange(len(names))  # summary/quantiles: one row per variant

        def visit(name, obj):
            if not isinstance(obj, h5py.Dataset) or "wall_time" in name:
                return
            if name in ("runs/reason", "runs/beyond_validity") or name.split("/")[-1] in ADDED_SINCE:
                return
            if name.startswith("ndo/") and single and "ndo" not in variant:
                return  # a run file holds /ndo only for a law that has an NDO (it was designed for every law)
            kind = estimate_kind(name)
            a = obj[()]
            if kind is None:
                out[name] = digest(a)
            elif single:
                if makes(variant, kind):
                    out[name] = digest(a)
            else:
                keep = np.array([makes(names[int(v)], kind) for v in rows_of(name)])
                out[name] = digest(a[keep])
        f.visititems(visit)
    return out


def fly(cli, d):
    for v in VARIANTS:
        subprocess.run([cli, "simulate", "paper", "--set", f"controller.variant={v}", "--out", f"{d}/paper_{v}.h5",
                        "--force"], check=True, stdout=subprocess.DEVNULL)
    # The paper's four variants only: the campaign has flown INDI too since.
    subprocess.run([cli, "campaign", "paper_robustness", "--runs", "50", "--threads", "2", "--out", f"{d}/c50.h5",
                    "--set", "campaign.variants=ndi,ndi_rbf,ndi_ndo,ndi_rbf_ndo",
                    "--force", "--quiet"], check=True, stdout=subprocess.DEVNULL)


def all_digests(d):
    return {os.path.basename(p): digests(p) for p in [f"{d}/paper_{v}.h5" for v in VARIANTS] + [f"{d}/c50.h5"]}


def main():
    if sys.argv[1:2] == ["record"]:
        print(json.dumps(all_digests(sys.argv[2]), indent=1, sort_keys=True))
        return 0
    cli = os.environ["FTCMC_CLI"]
    want = json.load(open(DIGESTS))
    with tempfile.TemporaryDirectory() as d:
        fly(cli, d)
        got = all_digests(d)
    # No /ndo in the run file of a law without one.
    return compare(want, got, lambda fname, name: name == "runs/reason" or
                   (name.startswith("ndo/") and fname.startswith("paper_") and "ndo" not in fname[6:-3]))


if __name__ == "__main__":
    sys.exit(main())
