"""The real engines: a single-node Slurm (munged, slurmctld -D, slurmd -D from Debian's packages, on
unused high ports, as root) flies a job array of 4 shards with the shipped sbatch scripts, one shard
made to fail; merge names the missing range; that index is resubmitted and the merge runs as a
dependent job; the result is the single-process file. The same under mpirun -n 2 (Debian's OpenMPI).
Without the packages, or without root for Slurm, the tests fail loudly when FTCMC_REQUIRE_CLUSTER=1
(CI) and are skipped with the reason otherwise; they never pass silently."""
import os
import shutil
import socket
import subprocess
import tempfile
import time
import unittest

from test_shards import CLI, ftcmc, same_file

HERE = os.path.dirname(os.path.abspath(__file__))
CLUSTER = os.path.join(HERE, "..", "..", "campaigns", "cluster")
REQUIRED = os.environ.get("FTCMC_REQUIRE_CLUSTER") == "1"


def missing(*programs):
    return [p for p in programs if shutil.which(p) is None and not os.path.exists(os.path.join("/usr/sbin", p))]


def need(test, condition, why):
    if condition:
        return
    if REQUIRED:
        test.fail("cluster test cannot run: " + why)
    test.skipTest(why)


class Daemons:
    """munged, slurmctld and slurmd in the foreground as children, stopped by PID, also on failure."""

    def __init__(self, d):
        self.d, self.procs = d, []
        host = socket.gethostname().split(".")[0]
        os.makedirs(os.path.join(d, "state"))
        os.makedirs(os.path.join(d, "spool"))
        os.makedirs(os.path.join(d, "munge"), mode=0o700)
        key = os.path.join(d, "munge", "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        self.socket = os.path.join(d, "munge", "munge.socket")
        port = 30000 + os.getpid() % 20000
        self.conf = os.path.join(d, "slurm.conf")
        with open(self.conf, "w") as f:
            f.write(f"""ClusterName=ftcmctest
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
SlurmctldPort={port}
SlurmdPort={port + 1}
AuthType=auth/munge
AuthInfo=socket={self.socket}
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
SlurmctldLogFile={d}/slurmctld.log
SlurmdLogFile={d}/slurmd.log
MpiDefault=none
NodeName={host} CPUs={os.cpu_count()} State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
        self.env = dict(os.environ, SLURM_CONF=self.conf)

    def start(self):
        m = self.d + "/munge"
        self.procs.append(subprocess.Popen(["munged", "-F", "-f", f"--socket={self.socket}", f"--key-file={m}/munge.key",
                                            f"--pid-file={m}/munged.pid", f"--log-file={m}/munged.log", f"--seed-file={m}/seed"],
                                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        t0 = time.time()
        while not os.path.exists(self.socket) and time.time() - t0 < 10:
            time.sleep(0.05)
        for daemon in ("slurmctld", "slurmd"):
            self.procs.append(subprocess.Popen([daemon, "-D", "-f", self.conf], env=self.env, stdout=subprocess.DEVNULL,
                                               stderr=subprocess.DEVNULL))
        t0 = time.time()
        while time.time() - t0 < 30:
            p = subprocess.run(["sinfo", "-h", "-o", "%T"], env=self.env, capture_output=True, text=True)
            if p.returncode == 0 and p.stdout.strip() in ("idle", "mixed", "allocated"):
                return
            time.sleep(0.2)
        raise RuntimeError("Slurm did not come up:\n" + self.log())

    def log(self):
        out = ""
        for name in ("slurmctld.log", "slurmd.log"):
            path = os.path.join(self.d, name)
            if os.path.exists(path):
                with open(path) as f:
                    out += f"--- {name}\n" + "".join(f.readlines()[-20:])
        return out

    def stop(self):
        for p in reversed(self.procs):
            p.terminate()
        for p in reversed(self.procs):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()

    def sbatch(self, *args, env):
        p = subprocess.run(["sbatch", "--parsable", *args], env=dict(self.env, **env), capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(p.stderr)
        return p.stdout.strip().split(";")[0]

    def wait(self, job, timeout=300):
        t0 = time.time()
        while time.time() - t0 < timeout:
            p = subprocess.run(["squeue", "-h", "-j", job], env=self.env, capture_output=True, text=True)
            if p.returncode == 0 and not p.stdout.strip():
                return
            time.sleep(0.5)
        raise RuntimeError(f"job {job} still queued after {timeout} s:\n" + self.log())


class Cluster(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="ftcmc-cluster-")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def test_slurm_job_array_with_a_failed_shard_resubmitted_and_a_dependent_merge(self):
        need(self, not missing("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo"),
             "Slurm and munge are not installed (bash cmake/install-deps.sh cluster installs them)")
        need(self, os.geteuid() == 0, "the single-node Slurm of this test runs as root (SlurmUser=root)")
        single = os.path.join(self.dir, "single.h5")
        code, text = ftcmc("campaign", "smoke", "--out", single, "--quiet")
        self.assertEqual(code, 0, text)
        shards = os.path.join(self.dir, "shards")
        os.makedirs(os.path.join(shards, "shard-2.h5"))  # a folder where shard 2 writes: that task fails
        env = {"FTCMC": CLI, "FTCMC_CAMPAIGN": "smoke", "FTCMC_SHARDS": "4", "FTCMC_OUT_DIR": shards,
               "FTCMC_MERGED": os.path.join(self.dir, "merged.h5")}
        slurm = Daemons(os.path.join(self.dir, "slurm"))
        try:
            slurm.start()
            logs = f"--output={self.dir}/%x-%A_%a.out"
            array = slurm.sbatch("--array=0-3", logs, f"--chdir={self.dir}", "--export=ALL",
                                 os.path.join(CLUSTER, "ftcmc_array.sbatch"), env=env)
            slurm.wait(array)
            self.assertEqual(sorted(os.listdir(shards)), ["shard-0.h5", "shard-1.h5", "shard-2.h5", "shard-3.h5"])
            self.assertTrue(os.path.isdir(os.path.join(shards, "shard-2.h5")))
            os.rmdir(os.path.join(shards, "shard-2.h5"))
            code, text = ftcmc("merge", "--out", env["FTCMC_MERGED"], shards)
            self.assertEqual(code, 2, text)
            self.assertIn("runs 4..5: shard 2 of 4", text)  # floor(2*8/4) .. floor(3*8/4) - 1
            again = slurm.sbatch("--array=2", logs, f"--chdir={self.dir}", "--export=ALL",
                                 os.path.join(CLUSTER, "ftcmc_array.sbatch"), env=env)
            merge = slurm.sbatch(f"--dependency=afterok:{again}", f"--output={self.dir}/merge-%j.out", f"--chdir={self.dir}",
                                 "--export=ALL", os.path.join(CLUSTER, "ftcmc_merge.sbatch"), env=env)
            slurm.wait(again)
            slurm.wait(merge)
        finally:
            slurm.stop()
        if not os.path.exists(env["FTCMC_MERGED"]):
            job_logs = ""
            for f in sorted(os.listdir(self.dir)):
                if f.endswith(".out"):
                    with open(os.path.join(self.dir, f)) as log:
                        job_logs += f"--- {f}\n" + log.read()
            self.fail("the dependent merge job wrote nothing:\n" + slurm.log() + job_logs)
        same_file(self, single, env["FTCMC_MERGED"], self.dir)

    def test_mpirun_two_ranks(self):
        need(self, not missing("mpirun"), "OpenMPI's mpirun is not installed (bash cmake/install-deps.sh cluster installs it)")
        single = os.path.join(self.dir, "single.h5")
        code, text = ftcmc("campaign", "smoke", "--out", single, "--quiet")
        self.assertEqual(code, 0, text)
        env = dict(os.environ, FTCMC=CLI, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                   OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_btl="self", OMPI_MCA_plm="isolated")
        merged = os.path.join(self.dir, "mpi.h5")
        p = subprocess.run(["bash", os.path.join(CLUSTER, "mpirun_shards.sh"), "smoke", "2", os.path.join(self.dir, "mpi"), merged],
                           env=env, capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertEqual(sorted(os.listdir(os.path.join(self.dir, "mpi"))), ["shard-0.h5", "shard-1.h5"])
        same_file(self, single, merged, self.dir)


if __name__ == "__main__":
    # Exit 77 (ctest's SKIP_RETURN_CODE) when a test was skipped, so that ctest shows it as skipped.
    result = unittest.main(exit=False, verbosity=2).result
    raise SystemExit(1 if (result.failures or result.errors) else 77 if result.skipped else 0)
