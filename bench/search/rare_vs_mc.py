#!/usr/bin/python3
"""ftcmc rare against crude Monte Carlo on the simulator. The crude MC reference is the campaign itself
(design = mc, one variant, R runs) with its Clopper-Pearson interval; rare runs K seeds and reports
each estimate, its stated CoV, and the spread of the K estimates. Then, to show whether the noise matters
in this case, the samples nearest the failure boundary are flown again at their fixed dispersion values
under fresh noise realisations: how many of them fail under some draws and pass under others.
Usage: bench/search/rare_vs_mc.py BUILD_DIR OUT_DIR [--campaign falsify_hard] [--variant ndi_rbf_ndo]
[--mc-runs 20000] [--seeds 5] [--method ce|subset|is] [--from FALSIFY.h5] [--samples-per-level 1000] [--max-levels L]
[--final-samples M]
[--noise-points 20] [--noise-runs 20] [--mc-reference K/N].
--mc-reference takes the crude MC reference as K failures in N runs of the same campaign measured before
(docs/search.md quotes them), instead of flying it again."""
import argparse
import json
import math
import os
import subprocess

import h5py
import numpy as np
from scipy.stats import beta


def ftcmc(cli, *args):
    p = subprocess.run([cli, *args], capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"ftcmc {' '.join(args)}: exit {p.returncode}: {p.stderr}")
    return p.stdout


def cp_interval(k, n, a=0.05):
    lo = beta.ppf(a / 2, k, n - k + 1) if k > 0 else 0.0
    hi = beta.ppf(1 - a / 2, k + 1, n - k) if k < n else 1.0
    return lo, hi


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("out")
    ap.add_argument("--campaign", default="falsify_hard")
    ap.add_argument("--variant", default="ndi_rbf_ndo")
    ap.add_argument("--mc-runs", type=int, default=20000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--samples-per-level", type=int, default=1000)
    ap.add_argument("--sampler", default="mma")
    ap.add_argument("--method", default="ce", help="ce (the CLI's default), subset (cross-entropy importance sampling) or is (with --from)")
    ap.add_argument("--from", dest="from_file", default=None, help="ce, is: a falsify file of the same box to start from")
    ap.add_argument("--max-levels", type=int, default=None, help="levels (subset) or stages (ce) at most")
    ap.add_argument("--final-samples", type=int, default=None, help="ce: the final sample (default N)")
    ap.add_argument("--noise-runs", type=int, default=20)
    ap.add_argument("--noise-points", type=int, default=20)
    ap.add_argument("--mc-reference", default=None, help="K/N: crude MC failures and runs measured before")
    ap.add_argument("--reuse", action="store_true", help="take the crude MC and rare results already in OUT_DIR")
    ap.add_argument("--set", action="append", default=[], help="campaign overrides for every run (key=value)")
    a = ap.parse_args()
    cli = os.path.join(a.build, "bin", "ftcmc")
    os.makedirs(a.out, exist_ok=True)
    user = [x for kv in a.set for x in ("--set", kv)]
    report = {"campaign": a.campaign, "variant": a.variant, "set": a.set}

    if a.mc_reference:
        k, n = (int(x) for x in a.mc_reference.split("/"))
        report["mc_source"] = "--mc-reference"
    else:
        mc = os.path.join(a.out, "mc.h5")
        if not (a.reuse and os.path.exists(mc)):
            ftcmc(cli, "campaign", a.campaign, "--runs", str(a.mc_runs), "--set", "campaign.variants=" + a.variant, "--set",
                  "campaign.design=mc", "--set", "output.histories=none", *user, "--out", mc, "--quiet")
        with h5py.File(mc) as f:
            failed = f["runs/status"][()] != 0
        k, n = int(failed.sum()), len(failed)
    p_mc = k / n
    lo, hi = cp_interval(k, n)
    report["mc"] = {"runs": n, "failures": k, "pf": p_mc, "ci95": [lo, hi], "cov": math.sqrt((1 - p_mc) / (p_mc * n)) if k else None}
    print(f"crude MC: {k}/{n} failed, p_f = {p_mc:.4g}, 95 % CI [{lo:.4g}, {hi:.4g}], CoV {report['mc']['cov']:.3f}")

    rows = []
    for s in range(1, a.seeds + 1):
        out = os.path.join(a.out, f"rare{s}.h5")
        if a.reuse and os.path.exists(out + ".json"):
            with open(out + ".json") as g:
                rows.append(json.load(g))
            continue
        method = ["--method", a.method] + (["--sampler", a.sampler] if a.method == "subset" else [])
        if a.max_levels is not None:
            method += ["--max-levels", str(a.max_levels)]
        if a.final_samples is not None:
            method += ["--final-samples", str(a.final_samples)]
        if a.from_file:
            method += ["--from", a.from_file]
        per_level = [] if a.method == "is" else ["--samples-per-level", str(a.samples_per_level)]  # is flies no stage
        r = json.loads(ftcmc(cli, "rare", a.campaign, "--variant", a.variant, *per_level,
                             *method, "--seed", str(s), *user, "--out", out, "--force", "--quiet", "--json"))
        with open(out + ".json", "w") as g:
            json.dump(r, g)
        rows.append(r)
        upper = f" (upper {r['cov_upper']:.3f})" if "cov_upper" in r else f" (ESS {r['ess']:.1f})"
        print(f"rare seed {s}: p_f = {r['pf']:.4g}, stated CoV {r['cov']:.3f}{upper}, "
              f"{r['simulations']} sims, levels {len(r['thresholds'])}, |p_f - p_mc| / (p_f CoV) = "
              f"{abs(r['pf'] - p_mc) / (r['pf'] * r['cov']):.2f}")
    pf = np.array([r["pf"] for r in rows])
    report["rare"] = rows
    report["rare_mean"] = float(pf.mean())
    report["rare_empirical_cov"] = float(pf.std(ddof=1) / pf.mean()) if len(pf) > 1 else None
    report["rare_mean_stated_cov"] = float(np.mean([r["cov"] for r in rows]))
    emp = report["rare_empirical_cov"]
    print(f"rare over {len(pf)} seeds: mean p_f {pf.mean():.4g}, empirical CoV {'n/a' if emp is None else f'{emp:.3f}'}, "
          f"mean stated CoV {report['rare_mean_stated_cov']:.3f}, mean sims {np.mean([r['simulations'] for r in rows]):.0f}")

    # Does the noise matter here? The K passing samples of rare1.h5 nearest to the failure boundary, each flown again at its fixed dispersion values under M fresh noise realisations (a
    # campaign of const keys): how many of them fail under some noise draws and pass under others.
    with h5py.File(os.path.join(a.out, "rare1.h5")) as f:
        keys = f.attrs["dispersed_keys"]
        keys = (keys.decode() if isinstance(keys, bytes) else keys).split(",")
        margin = f["runs/safety_margin"][()]
        # A failed run stops at its trip, so its margin sits just below 0 however deep the failure:
        # the boundary is where the passing samples with the smallest margins lie.
        passing = np.flatnonzero(f["runs/status"][()] == 0)
        near = passing[np.argsort(margin[passing])[:a.noise_points]]
        points = [{k: float(f["runs/" + k][i]) for k in keys} for i in near]
        near_margins = margin[near]
    report["noise"] = []
    for i, values in zip(near, points):
        sets = []
        for key, v in values.items():
            sets += ["--set", f"dispersions.{key}=const({v!r})"]
        noise = os.path.join(a.out, "noise.h5")
        ftcmc(cli, "campaign", a.campaign, "--runs", str(a.noise_runs), "--set", "campaign.variants=" + a.variant,
              "--set", "campaign.seed=99", *user, *sets, "--out", noise, "--force", "--quiet")
        with h5py.File(noise) as f:
            nf = int((f["runs/status"][()] != 0).sum())
        report["noise"].append({"run": int(i), "margin": float(margin[i]), "failures": nf, "draws": a.noise_runs})
    mixed = sum(1 for r in report["noise"] if 0 < r["failures"] < r["draws"])
    print(f"noise: of the {len(points)} passing samples of rare1.h5 nearest the boundary (margin <= "
          f"{np.max(near_margins):.3g}), {mixed} fail under some of {a.noise_runs} noise draws and pass under others; "
          "failures per point: " + ", ".join(str(r["failures"]) for r in report["noise"]))
    with open(os.path.join(a.out, "rare_vs_mc.json"), "w") as g:
        json.dump(report, g, indent=1)


if __name__ == "__main__":
    main()
