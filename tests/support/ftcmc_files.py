"""What the Python CLI tests share: running the binary under test with a clean scheduler environment,
and comparing two ftcmc files as h5diff does with only the provenance attributes and the measured
wall time left out."""
import os
import shutil
import subprocess

import h5py

CLI = os.environ["FTCMC_CLI"]
PROVENANCE = ("created", "command", "merged_from", "simd")
MEASURED = ("/runs/wall_time", "/summary/quantiles/wall_time")


def ftcmc(*args, env=None, cwd=None):
    """Runs ftcmc without any scheduler's variables from the caller; returns (exit code, stdout + stderr)."""
    full = dict(os.environ)
    for k in [k for k in full if k.startswith(("SLURM_", "OMPI_", "PMI", "FTCMC_SHARD", "AWS_BATCH", "JOB_COMPLETION"))]:
        del full[k]
    full.update(env or {})
    p = subprocess.run([CLI, *args], env=full, cwd=cwd, capture_output=True, text=True, errors="replace")
    return p.returncode, p.stdout + p.stderr


def fly_shards(campaign, folder, n, *args):
    """Flies a campaign as n shards, folder/s0.h5 ... s{n-1}.h5; returns their paths. A shard that
    fails raises AssertionError with ftcmc's exit code and text."""
    paths = []
    for i in range(n):
        p = os.path.join(folder, f"s{i}.h5")
        code, text = ftcmc("campaign", campaign, "--shard", f"{i}/{n}", "--out", p, *args)
        if code != 0:
            raise AssertionError(f"shard {i}/{n} of {campaign}: exit {code}: {text}")
        paths.append(p)
    return paths


def same_file(test, a, b, tmp):
    """h5diff of a and b with the provenance attributes removed from copies and the wall time left out."""
    copies = []
    for i, src in enumerate((a, b)):
        dst = os.path.join(tmp, f"cmp{i}.h5")
        shutil.copy(src, dst)
        with h5py.File(dst, "r+") as f:
            for k in PROVENANCE:
                if k in f.attrs:
                    del f.attrs[k]
        copies.append(dst)
    args = ["h5diff", "-c"]
    for p in MEASURED:
        args += ["--exclude-path", p]
    p = subprocess.run(args + copies, capture_output=True, text=True)
    test.assertEqual(p.returncode, 0, p.stdout + p.stderr)
    with h5py.File(copies[0]) as x, h5py.File(copies[1]) as y:  # h5diff skips attributes only one file has
        test.assertEqual(sorted(x.attrs.keys()), sorted(y.attrs.keys()))
