#!/usr/bin/python3
"""Falsification benchmark, reported as ARCH-COMP reports falsification: for each problem and method,
10 seeds on the same budget; success rate, and median and mean simulations to falsify (over the
successful seeds). Problems: the paper_robustness box for each variant, and the falsify_hard box.
Every search is its own process on one thread (two at a time on 2 cores); simulations, not time,
are what is compared. Usage: bench/search/falsify_bench.py BUILD_DIR OUT_DIR [--seeds 10] [--budget 1000]
[--methods lhs-cobyla,...] [--problems paper_robustness:ndi,...] [--first-seed 1] [--extra '--start-points 15']. Prints a Markdown table and writes
OUT_DIR/falsify_bench.json."""
import argparse
import concurrent.futures as cf
import json
import os
import statistics
import subprocess

PROBLEMS = ["paper_robustness:ndi", "paper_robustness:ndi_rbf", "paper_robustness:ndi_ndo", "paper_robustness:ndi_rbf_ndo",
            "falsify_hard:ndi_rbf_ndo", "falsify_hard:ndi_rbf"]
METHODS = ["lhs-cobyla", "lhs-bobyqa", "lhs-sbplx", "crs2", "direct-l", "isres", "random"]


def run(cli, out_dir, problem, method, seed, budget, extra):
    campaign, variant = problem.split(":")
    out = os.path.join(out_dir, f"{campaign}-{variant}-{method}-{seed}.h5")
    p = subprocess.run([cli, "falsify", campaign, "--variant", variant, "--method", method, "--seed", str(seed),
                        "--budget", str(budget), "--threads", "1", "--out", out, "--force", "--quiet", "--json", *extra],
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{problem} {method} {seed}: exit {p.returncode}: {p.stderr}")
    r = json.loads(p.stdout)
    os.remove(out)
    return {"problem": problem, "method": method, "seed": seed, "falsified": r["falsified"], "simulations": r["simulations"],
            "best_margin": r["best_margin"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("out")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--budget", type=int, default=1000)
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--problems", default=",".join(PROBLEMS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--extra", default="", help="more falsify options, e.g. '--start-points 15'")
    a = ap.parse_args()
    cli = os.path.join(a.build, "bin", "ftcmc")
    os.makedirs(a.out, exist_ok=True)
    jobs = [(pr, m, s) for pr in a.problems.split(",") for m in a.methods.split(",") for s in range(a.first_seed, a.first_seed + a.seeds)]
    rows = []
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for r in ex.map(lambda j: run(cli, a.out, *j, a.budget, a.extra.split()), jobs):
            rows.append(r)
    with open(os.path.join(a.out, "falsify_bench.json"), "w") as f:
        json.dump({"budget": a.budget, "seeds": a.seeds, "runs": rows}, f, indent=1)
    print(f"budget {a.budget} simulations, seeds {a.first_seed}..{a.first_seed + a.seeds - 1} per cell {a.extra}; sims = simulations to falsify over the successful seeds\n")
    print("| problem | method | falsified | median sims | mean sims | best margin (median) |")
    print("|---|---|---|---|---|---|")
    for pr in a.problems.split(","):
        for m in a.methods.split(","):
            cell = [r for r in rows if r["problem"] == pr and r["method"] == m]
            ok = [r["simulations"] for r in cell if r["falsified"]]
            med = statistics.median(ok) if ok else float("nan")
            mean = statistics.mean(ok) if ok else float("nan")
            bm = statistics.median(r["best_margin"] for r in cell)
            print(f"| {pr} | {m} | {len(ok)}/{len(cell)} | {med:g} | {mean:.1f} | {bm:.4g} |")


if __name__ == "__main__":
    main()
