#!/usr/bin/env python3
"""Results stay bit for bit what they were when they were recorded: SHA-256 digests of every /runs and
/timeseries dataset of paper_robustness (200 runs, all its laws), paper_sensitivity (32 base points),
a falsify and a rare search of falsify_hard and a 3-shard paper_robustness merged, and of every dataset
of `ftcmc simulate paper` for every shipped law.

Left out: provenance (the attributes), the measured wall time, /ndo of a law without an NDO (a
run file holds it only for the laws that have one), and /runs/reason, the failure's text, reworded
since to name the axis and the time ("roll error 10.3 deg > 10 deg at 25.47 s"; its status, t_fail
and margins are digested and unchanged), and /runs/beyond_validity, a column added since that marks
the rows whose draws pass a model's data range (tests/post/test_query.py checks it). The metrics
recovered and time_outside (digests.ADDED_SINCE), added since, are left out the same way. First recorded
before the campaign was compiled once (the model/run split), by the build of commit 6164a06 (g++ 12.2,
Release); recorded again, once, when the loop's transcendental functions moved from libm to ftcmc's
own kernels (src/util/vmath.h), which changes results in their last bits (bench/README.md, "Vector
math", measures by how much); and again when the paper's law became one kernel for one lane and for
SIMD lanes (src/control/paper_law_kernel.h: a closed-form inner-loop solve, fixed summation orders,
a branch-free angle wrap), which changed the five paper laws' last bits and left INDI's as they were
(bench/README.md, "The law in lanes"); and again when INDI became such a kernel too
(src/control/indi_kernel.h), which changed the last bits of indi and indi_ndo only.

  model_identity.py check            (FTCMC_CLI names the binary)
  model_identity.py record           (prints the digests of the same files flown by FTCMC_CLI)
"""
import json
import os
import subprocess
import sys
import tempfile

import h5py

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from digests import ADDED_SINCE, compare, digest  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DIGESTS = os.path.join(HERE, "model_identity.json")
LAWS = ["ndi", "ndi_rbf", "ndi_ndo", "ndi_rbf_ndo", "ndi_rbf_ndo_ext", "indi", "indi_ndo"]
NDO_LAWS = {"ndi_ndo", "ndi_rbf_ndo", "ndi_rbf_ndo_ext", "indi_ndo"}


def digests(path, groups, law=None):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if not isinstance(obj, h5py.Dataset) or "wall_time" in name or name.split("/")[0] not in groups:
                return
            if name in ("runs/reason", "runs/beyond_validity") or name.split("/")[-1] in ADDED_SINCE:
                return
            if name.startswith("ndo/") and law not in NDO_LAWS:
                return
            out[name] = digest(obj[()])
        f.visititems(visit)
    return out


def run(cli, *args):
    subprocess.run([cli, *args, "--force"], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def fly(cli, d):
    files = {}
    for law in LAWS:
        out = f"{d}/paper_{law}.h5"
        run(cli, "simulate", "paper", "--set", f"controller.variant={law}", "--out", out)
        files[os.path.basename(out)] = digests(out, ("timeseries", "metrics", "summary", "ndo"), law)
    camp = ("runs", "timeseries")
    run(cli, "campaign", "paper_robustness", "--runs", "200", "--threads", "2", "--out", f"{d}/robust.h5", "--quiet")
    files["robust.h5"] = digests(f"{d}/robust.h5", camp)
    run(cli, "campaign", "paper_sensitivity", "--runs", "32", "--threads", "2", "--out", f"{d}/sens.h5", "--quiet")
    files["sens.h5"] = digests(f"{d}/sens.h5", camp)
    run(cli, "falsify", "falsify_hard", "--variant", "ndi_rbf_ndo", "--budget", "60", "--seed", "4", "--threads", "2",
        "--out", f"{d}/falsify.h5", "--quiet")
    files["falsify.h5"] = digests(f"{d}/falsify.h5", camp + ("falsify",))
    # Subset simulation without the noise check, as recorded (the check adds rows, not changes them).
    run(cli, "rare", "falsify_hard", "--variant", "ndi_rbf_ndo", "--method", "subset", "--noise-check", "0", "--samples-per-level", "100",
        "--max-levels", "3", "--seed", "3",
        "--threads", "2", "--out", f"{d}/rare.h5", "--quiet")
    files["rare.h5"] = digests(f"{d}/rare.h5", camp)
    os.mkdir(f"{d}/shards")
    for i in range(3):
        run(cli, "campaign", "paper_robustness", "--runs", "60", "--shard", f"{i}/3", "--threads", "2",
            "--out", f"{d}/shards/s{{shard}}.h5", "--quiet")
    run(cli, "merge", "--out", f"{d}/merged.h5", f"{d}/shards", "--quiet")
    files["merged.h5"] = digests(f"{d}/merged.h5", camp)
    return files


def main():
    cli = os.environ["FTCMC_CLI"]
    with tempfile.TemporaryDirectory() as d:
        got = fly(cli, d)
    if sys.argv[1:2] == ["record"]:
        print(json.dumps(got, indent=1, sort_keys=True))
        return 0
    with open(DIGESTS) as f:
        want = json.load(f)
    return compare(want, got, skip=lambda fname, name: name == "runs/reason")


if __name__ == "__main__":
    sys.exit(main())
