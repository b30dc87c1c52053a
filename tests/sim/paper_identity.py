#!/usr/bin/env python3
"""The shipped laws fly bit-identically to the recorded build: SHA-256 digests of every dataset of
the paper scenario (each of the paper's four variants) and of a 50-run paper_robustness campaign.

The digests were recorded with the build before the control laws moved behind control::Controller
(commit 20fa0f5, g++ 12.2, Release). Left out: provenance (attributes, wall_time) and the
estimation channels and metrics, which became NaN for laws that make no such estimate.

  paper_identity.py check            (FTCMC_CLI names the binary)
  paper_identity.py record DIR       (prints the digests of DIR/paper_<v>.h5 and DIR/c50.h5)
"""
import hashlib, json, os, subprocess, sys, tempfile

import h5py
import numpy as np

VARIANTS = ["ndi", "ndi_rbf", "ndi_ndo", "ndi_rbf_ndo"]
SKIP = ("est", "wall_time")
HERE = os.path.dirname(os.path.abspath(__file__))
DIGESTS = os.path.join(HERE, "paper_identity.json")


def digests(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and not any(s in name for s in SKIP):
                a = obj[()]
                if isinstance(a, np.ndarray) and a.dtype.kind in "fiu":
                    data = np.ascontiguousarray(a.astype(a.dtype.newbyteorder("<"))).tobytes()
                else:
                    data = repr(a.tolist() if isinstance(a, np.ndarray) else a).encode()
                out[name] = hashlib.sha256(data).hexdigest()[:20]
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
    bad = []
    for fname, ds in want.items():
        for name, h in ds.items():
            if got.get(fname, {}).get(name) != h:
                bad.append(f"{fname}:/{name}")
        for name in got.get(fname, {}):
            if name not in ds:
                bad.append(f"{fname}:/{name} (new dataset, no recorded digest)")
    if bad:
        print(f"{len(bad)} datasets differ from the recorded build:\n  " + "\n  ".join(bad[:40]))
        return 1
    print(f"identical: {sum(len(v) for v in want.values())} datasets in {len(want)} files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
