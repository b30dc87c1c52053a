"""The law "fmu" (src/control/fmu_law.cpp): a control law in C (tests/control/fmu/test_law.c) exported
as an FMI 2.0 co-simulation FMU and flown by the stock ftcmc.

- The PD FMU gives the same bits as the C++ PD law of examples/custom_controller on smoke and on 50
  runs of paper_robustness, its gain dispersed included; with its own throttle output (the same PI
  arithmetic) it gives the bits of ftcmc's airspeed hold; its fault estimates reach the metrics.
- Refusals with the file and the variable: wrong causality or variability, an input ftcmc does not
  feed, a mapping to a variable the FMU lacks, a required output missing, no linux64 binary, a
  damaged archive, FMI 3.0, model exchange only, an unknown parameter key.
- An error status or a crash inside the FMU at some runs ends those runs as solver_failure with the
  FMU's message; the campaign goes on. Failures on instantiation likewise.
- Thread count, shards + merge, replay (refused for an FMU whose SHA-256 differs), falsify, rare,
  simulate and bench fly it; an FMU allowed once per process flies on one worker at a time; its
  temporary folder goes at exit and after SIGTERM.
Run with Debian's python3 (h5py, numpy): FTCMC_CLI, FTCMC_PD_CLI (ftcmc with the C++ PD law),
FTCMC_TEST_FMU (the PD FMU built by the tests' CMake)."""
import glob
import hashlib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest
import zipfile

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ftcmc_files import CLI, fly_shards, ftcmc, same_file  # noqa: E402

PD_CLI = os.environ["FTCMC_PD_CLI"]
FMU = os.environ["FTCMC_TEST_FMU"]
DOCS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs", "controller.md")
SKIP_COLUMNS = ("wall_time", "variant", "variant_name")


def pd_ftcmc(*args):
    p = subprocess.run([PD_CLI, *args], capture_output=True, text=True, errors="replace")
    return p.returncode, p.stdout + p.stderr


def rows_by_variant(path):
    """{variant name: {column: values in run order}}."""
    with h5py.File(path, "r") as f:
        r = f["runs"]
        names = [n.decode() if isinstance(n, bytes) else n for n in r["variant_name"][()]]
        out = {}
        for name in sorted(set(names)):
            sel = np.array([n == name for n in names])
            out[name] = {k: r[k][()][sel] for k in r.keys() if k not in SKIP_COLUMNS}
        return out


def histories_by_variant(path):
    """{variant index: {run: {channel: samples}}} of the runs whose history the file keeps."""
    with h5py.File(path, "r") as f:
        t = f["timeseries"]
        runs, variants, length = t["index_run"][()], t["index_variant"][()], t["length"][()]
        channels = [k for k in t.keys() if k not in ("channel_names", "channel_units", "index_run", "index_variant", "length")]
        out = {}
        for i, (k, v) in enumerate(zip(runs, variants)):
            out.setdefault(int(v), {})[int(k)] = {c: t[c][i, : length[i]] for c in channels}
        return out


def assert_same_rows(test, a, b, skip=()):
    test.assertEqual(sorted(a), sorted(b))
    for col in a:
        if col in skip:
            continue
        x, y = a[col], b[col]
        if x.dtype.kind == "f":
            test.assertTrue(np.array_equal(x, y, equal_nan=True), f"{col}: {x} != {y}")
        else:
            test.assertEqual(list(x), list(y), col)


def variant_fmu(dst, edit=lambda xml: xml, drop_linux=False, resources=(), extra_binary=None):
    """A copy of the PD FMU with its description edited, its linux64 binary dropped or resource files added."""
    with zipfile.ZipFile(FMU) as src, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as out:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            if drop_linux and item.filename.startswith("binaries/linux64"):
                continue
            out.writestr(item.filename, data)
        for name in resources:
            out.writestr("resources/" + name, "flag for the test FMU\n")
        if extra_binary:
            out.writestr(extra_binary, b"MZ not a real binary")
    return dst


def add_variables(xml, lines):
    """Appends ScalarVariables (and the outputs among them to ModelStructure)."""
    n = xml.count("<ScalarVariable ")
    unknowns = "".join(f'      <Unknown index="{n + 1 + i}"/>\n' for i, l in enumerate(lines) if 'causality="output"' in l)
    xml = xml.replace("  </ModelVariables>", "".join("    " + l + "\n" for l in lines) + "  </ModelVariables>")
    return xml.replace("    </Outputs>", unknowns + "    </Outputs>")


ESTIMATE_OUTPUTS = [
    '<ScalarVariable name="throttle_cmd" valueReference="23" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>',
    *[f'<ScalarVariable name="fault_est_{s}_rad" valueReference="{27 + i}" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>'
      for i, s in enumerate("ear")],
    *[f'<ScalarVariable name="gyro_fault_est_{s}_rad_s" valueReference="{30 + i}" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>'
      for i, s in enumerate("pqr")],
    '<ScalarVariable name="est_value" valueReference="44" causality="parameter" variability="tunable" initial="exact"><Real start="0.01" unit="rad"/></ScalarVariable>',
]


def write_campaign(path, base, variants, dispersions=(), extra=""):
    """A campaign file: a shipped one flying `variants`, with dispersions and lines added."""
    with open(os.path.join(os.environ["FTCMC_DATA_DIR"], base)) as f:
        text = f.read()
    text = text.replace("scenario = scenarios/paper.ini", "scenario = " + os.path.join(os.environ["FTCMC_DATA_DIR"], "scenarios", "paper.ini"))
    text = re.sub(r"(?m)^variants = .*$", "variants = " + variants, text)
    text = text.replace("[dispersions]\n", "[dispersions]\n" + "".join(d + "\n" for d in dispersions))
    with open(path, "w") as f:
        f.write(text + "\n" + extra)
    return path


class FmuLaw(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="ftcmc-fmu-test-")
        cls.fmu = os.path.join(cls.tmp, "pd.fmu")
        shutil.copy(FMU, cls.fmu)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def fly(self, *args, cli=ftcmc):
        code, text = cli(*args)
        self.assertEqual(code, 0, text)
        return text

    def refused(self, *args, must=()):
        out = self.path("refused.h5")
        code, text = ftcmc(*args, "--out", out, "--quiet")
        self.assertEqual(code, 2, text)
        self.assertFalse(os.path.exists(out), "a refused campaign wrote its output")
        for m in must:
            self.assertIn(m, text)
        return text

    # ---- the same bits as the C++ law -----------------------------------------------------------

    def test_same_bits_as_the_cpp_pd_law_on_smoke(self):
        out = self.path("smoke_pd.h5")
        self.fly("campaign", "smoke", "--set", "campaign.variants=pd,fmu", "--set", f"fmu.path={self.fmu}",
                 "--set", "output.histories=all", "--out", out, "--quiet", cli=pd_ftcmc)
        rows = rows_by_variant(out)
        assert_same_rows(self, rows["pd"], rows["fmu"])
        self.assertTrue(np.all(np.isfinite(rows["fmu"]["t_end"])))
        self.assertGreater(float(np.min(rows["fmu"]["t_end"])), 10.0)  # flown long enough to compare something
        h = histories_by_variant(out)
        self.assertEqual(sorted(h[0]), sorted(h[1]))
        for k in h[0]:
            for ch in h[0][k]:
                self.assertTrue(np.array_equal(h[0][k][ch], h[1][k][ch], equal_nan=True), f"run {k} channel {ch}")

    def test_same_bits_on_50_runs_of_paper_robustness_with_the_gain_dispersed(self):
        out = self.path("robust_pd.h5")
        # Flown on past a failure (the PD law fails most of these runs), so that every run is compared over its 60 s.
        self.fly("campaign", "paper_robustness", "--runs", "50", "--set", "campaign.variants=pd,fmu", "--set", f"fmu.path={self.fmu}",
                 "--set", "output.histories=none", "--set", "failure.stop=false", "--out", out, "--quiet", cli=pd_ftcmc)
        rows = rows_by_variant(out)
        assert_same_rows(self, rows["pd"], rows["fmu"])
        self.assertEqual(len(rows["fmu"]["status"]), 50)
        self.assertGreaterEqual(int(np.sum(rows["fmu"]["t_end"] == 60.0)), 45)  # (one diverges after its failure)
        # The gain dispersed: pd.kp in the C++ law, fmu.param.kp in the FMU, the same draws.
        a, b = self.path("kp_cpp.h5"), self.path("kp_fmu.h5")
        write_campaign(self.path("kp_cpp.ini"), "smoke.ini", "pd", ["pd.kp = uniform(60, 140)"])
        write_campaign(self.path("kp_fmu.ini"), "smoke.ini", "fmu", ["fmu.param.kp = uniform(60, 140)"], f"[fmu]\npath = {self.fmu}\n")
        self.fly("campaign", self.path("kp_cpp.ini"), "--out", a, "--quiet", cli=pd_ftcmc)
        self.fly("campaign", self.path("kp_fmu.ini"), "--out", b, "--quiet")
        ra, rb = rows_by_variant(a)["pd"], rows_by_variant(b)["fmu"]
        self.assertTrue(np.array_equal(ra.pop("pd.kp"), rb.pop("fmu.param.kp")))
        assert_same_rows(self, ra, rb)
        with h5py.File(b) as f:
            self.assertEqual(f["runs/fmu.param.kp"].attrs["units"], b"1/s2")  # the unit the FMU declares
            self.assertGreater(len(set(f["runs/att_rms_theta"][()])), 4)

    def test_own_throttle_gives_the_airspeed_holds_bits_and_estimates_reach_the_metrics(self):
        est = variant_fmu(self.path("estimates.fmu"), lambda x: add_variables(x, ESTIMATE_OUTPUTS))
        a, b = self.path("est_a.h5"), self.path("est_b.h5")
        self.fly("campaign", "smoke", "--set", "campaign.variants=fmu", "--set", f"fmu.path={self.fmu}", "--out", a, "--quiet")
        self.fly("campaign", "smoke", "--set", "campaign.variants=fmu", "--set", f"fmu.path={est}", "--set", "fmu.param.est_value=0.02",
                 "--out", b, "--quiet")
        ra, rb = rows_by_variant(a)["fmu"], rows_by_variant(b)["fmu"]
        estimates = [k for k in ra if k.startswith(("actuator_est_rms", "gyro_est_rms"))]
        self.assertEqual(len(estimates), 6)
        assert_same_rows(self, ra, rb, skip=estimates)
        for k in estimates:
            self.assertTrue(np.all(np.isnan(ra[k])), k)  # no estimate, no error
        # Where a fault acts long enough for the window, the constant estimate's error is measured.
        self.assertTrue(np.any(np.isfinite(rb["gyro_est_rms_p"])))
        with h5py.File(b) as f:
            est_p = f["timeseries/gyro_fault_est_p"][0]
            self.assertTrue(np.all(est_p[np.isfinite(est_p)] == np.float32(0.01)))

    # ---- refusals --------------------------------------------------------------------------------

    def test_refusals_name_the_file_and_the_variable(self):
        base = ("campaign", "smoke", "--set", "campaign.variants=fmu")

        def with_fmu(name, **kw):
            return (*base, "--set", f"fmu.path={variant_fmu(self.path(name), **kw)}")

        t = self.refused(*with_fmu("causality.fmu", edit=lambda x: x.replace('name="phi_m_rad" valueReference="3" causality="input"',
                                                                             'name="phi_m_rad" valueReference="3" causality="output"')),
                         must=("causality.fmu:modelDescription.xml:", "phi_m_rad", "causality output", "needs causality input"))
        self.assertRegex(t, r"modelDescription\.xml:\d+")
        self.refused(*with_fmu("variability.fmu", edit=lambda x: x.replace('name="q_m_rad_s" valueReference="1" causality="input" variability="continuous"',
                                                                          'name="q_m_rad_s" valueReference="1" causality="input" variability="fixed"')),
                     must=("q_m_rad_s", "variability fixed", "discrete or continuous"))
        renamed = variant_fmu(self.path("renamed.fmu"), edit=lambda x: x.replace('name="phi_m_rad"', 'name="RollMeas"'))
        self.refused(*base, "--set", f"fmu.path={renamed}", must=("RollMeas", "is an input that ftcmc does not feed", "[fmu.map]"))
        self.refused(*base, "--set", f"fmu.path={self.fmu}", "--set", "fmu.map.theta_m_rad=phi_m_rad",
                     must=("fmu.map.theta_m_rad", "phi_m_rad feeds already"))
        self.refused(*base, "--set", f"fmu.path={renamed}", "--set", "fmu.unfed=RollMeas, Nothing", must=("fmu.unfed", "'Nothing' is not an input"))
        self.refused(*base, "--set", f"fmu.path={self.fmu}", "--set", "fmu.unfed=phi_m_rad", must=("fmu.unfed", "is fed by a signal"))
        self.fly(*base, "--set", f"fmu.path={renamed}", "--set", "fmu.unfed=RollMeas", "--runs", "1", "--out", self.path("unfed.h5"), "--quiet")
        self.refused(*base, "--set", f"fmu.path={self.fmu}", "--set", "fmu.map.phi_m_rad=RollMeas",
                     must=("fmu.map.phi_m_rad", "RollMeas", "does not declare"))
        self.refused(*base, "--set", f"fmu.path={self.fmu}", "--set", "fmu.map.phi_measured=x", must=("fmu.map.phi_measured", "not a signal"))
        self.refused(*with_fmu("no_elevator.fmu", edit=lambda x: re.sub(r'\s*<ScalarVariable name="delta_e_cmd_rad".*?</ScalarVariable>', "", x)),
                     must=("delta_e_cmd_rad", "is not declared", "elevator command"))
        self.refused(*with_fmu("windows.fmu", drop_linux=True, extra_binary="binaries/win64/ftcmc_test_law.dll"),
                     must=("windows.fmu", "no binary for this platform", "binaries/linux64/ftcmc_test_law.so", "win64"))
        self.refused(*with_fmu("fmi3.fmu", edit=lambda x: x.replace('fmiVersion="2.0"', 'fmiVersion="3.0"')), must=("fmiVersion", "'3.0'", "FMI 2.0"))
        self.refused(*with_fmu("me.fmu", edit=lambda x: x.replace("<CoSimulation ", "<ModelExchange ")),
                     must=("model-exchange", "co-simulation"))
        self.refused(*with_fmu("bad_xml.fmu", edit=lambda x: x.replace("</ModelVariables>", "</ModelVariable>")), must=("bad_xml.fmu:modelDescription.xml", "XML"))
        self.refused(*base, "--set", f"fmu.path={self.fmu}", "--set", "fmu.param.kq=1", must=("fmu.param.kq", "no parameter 'kq'", "kp"))
        self.refused(*base, "--set", f"fmu.path={self.fmu}", "--set", "fmu.param.ftcmc_dt_s=1", must=("fmu.param.ftcmc_dt_s", "set by ftcmc"))
        self.refused(*base, "--set", f"fmu.path={self.fmu}", "--set", "fmu.param.kp=fast", must=("fmu.param.kp",))
        self.refused(*base, "--set", f"fmu.path={self.path('absent.fmu')}", must=("absent.fmu", "no such FMU file"))
        self.refused(*base, must=("fmu.path",))
        # Damaged archives: cut short, and one byte of the binary changed (its CRC).
        with open(self.fmu, "rb") as f:
            data = f.read()
        with open(self.path("cut.fmu"), "wb") as f:
            f.write(data[: len(data) // 2])
        self.refused(*base, "--set", f"fmu.path={self.path('cut.fmu')}", must=("cut.fmu", "not a readable zip archive"))
        with zipfile.ZipFile(self.fmu) as z:
            info = z.getinfo("binaries/linux64/ftcmc_test_law.so")
        flipped = bytearray(data)
        with open(self.fmu, "rb") as f:
            f.seek(info.header_offset + 26)
            n, m = int.from_bytes(f.read(2), "little"), int.from_bytes(f.read(2), "little")
        at = info.header_offset + 30 + n + m + info.compress_size // 2
        flipped[at] ^= 0xFF
        with open(self.path("crc.fmu"), "wb") as f:
            f.write(bytes(flipped))
        self.refused(*base, "--set", f"fmu.path={self.path('crc.fmu')}", must=("crc.fmu", "ftcmc_test_law.so"))
        # An entry that would land outside the unpacked folder.
        slip = variant_fmu(self.path("slip.fmu"))
        with zipfile.ZipFile(slip, "a") as z:
            z.writestr(zipfile.ZipInfo("../escape.txt"), "outside")
        self.refused(*base, "--set", f"fmu.path={slip}", must=("slip.fmu", "'../escape.txt' would be unpacked outside its folder"))
        self.assertFalse(glob.glob(os.path.join(tempfile.gettempdir(), "escape.txt")))
        # A renamed input flies once mapped, with the bits of the original.
        a, b = self.path("mapped.h5"), self.path("unmapped.h5")
        self.fly(*base, "--set", f"fmu.path={renamed}", "--set", "fmu.map.phi_m_rad=RollMeas", "--runs", "2", "--out", a, "--quiet")
        self.fly(*base, "--set", f"fmu.path={self.fmu}", "--runs", "2", "--out", b, "--quiet")
        ra, rb = rows_by_variant(a)["fmu"], rows_by_variant(b)["fmu"]
        assert_same_rows(self, ra, rb)

    # ---- failures inside the FMU ----------------------------------------------------------------

    def test_an_error_status_or_a_crash_at_some_runs_is_those_runs_solver_failure(self):
        for param, message in (("error_at_s", "fmi2DoStep returned fmi2Error"), ("crash_at_s", "the FMU crashed (SIGSEGV) in fmi2DoStep")):
            with self.subTest(param):
                c = write_campaign(self.path(f"{param}.ini"), "smoke.ini", "fmu", [f"fmu.param.{param} = uniform(-60, 50)"],
                                   f"[fmu]\npath = {self.fmu}\n")
                out = self.path(f"{param}.h5")
                self.fly("campaign", c, "--runs", "16", "--out", out, "--quiet")
                with h5py.File(out) as f:
                    r = f["runs"]
                    at, status, t_fail = r[f"fmu.param.{param}"][()], r["status_name"][()], r["t_fail"][()]
                    reason = [x.decode() for x in r["reason"][()]]
                    self.assertEqual(len(at), 16)
                    solver = [s == b"solver_failure" for s in status]
                    self.assertGreater(sum(solver), 2)
                    for i in range(16):
                        if at[i] < 0:
                            self.assertFalse(solver[i], reason[i])
                        elif solver[i]:
                            # the first control step at or after the time the FMU fails
                            self.assertGreaterEqual(t_fail[i], at[i] - 1e-12)
                            self.assertLess(t_fail[i], at[i] + 0.005 + 1e-9)
                            self.assertIn(message, reason[i])
                            if param == "error_at_s":
                                self.assertIn("division by zero in the gain schedule", reason[i])
                        else:
                            self.assertLess(t_fail[i], at[i], reason[i])  # another criterion tripped first

    def test_after_fmi2Fatal_or_a_crash_of_a_once_per_process_fmu_no_call_is_made(self):
        # fmi2Fatal: FMI 2.0 allows no further call into the FMU; every later run of the process fails at once.
        out = self.path("fatal.h5")
        self.fly("campaign", "smoke", "--set", "campaign.variants=fmu,ndi", "--set", f"fmu.path={self.fmu}", "--set", "fmu.param.fatal_at_s=5",
                 "--threads", "1", "--out", out, "--quiet")
        rows = rows_by_variant(out)
        reasons = [x.decode() for x in rows["fmu"]["reason"]]
        self.assertIn("fmi2DoStep returned fmi2Fatal at t = 5 s: fatal: the solver's workspace is corrupt", reasons[0])
        self.assertTrue(all(x.startswith("an earlier run got fmi2Fatal from fmi2DoStep") for x in reasons[1:]), reasons[1])
        self.assertTrue(all(s == b"solver_failure" for s in rows["fmu"]["status_name"]))
        self.assertFalse(any(s == b"solver_failure" for s in rows["ndi"]["status_name"]))
        # A crash of an FMU that allows one instance per process: the crashed one is never freed, so no
        # other is made (the test FMU would refuse it: "a second instance in one process").
        once = variant_fmu(self.path("once_crash.fmu"), lambda x: x.replace("<CoSimulation ", '<CoSimulation canBeInstantiatedOnlyOncePerProcess="true" '),
                           resources=("only_once",))
        out = self.path("once_crash.h5")
        self.fly("campaign", "smoke", "--set", "campaign.variants=fmu", "--set", f"fmu.path={once}", "--set", "fmu.param.crash_at_s=5",
                 "--threads", "2", "--out", out, "--quiet")
        reasons = [x.decode() for x in rows_by_variant(out)["fmu"]["reason"]]
        self.assertEqual(sum("the FMU crashed (SIGSEGV) in fmi2DoStep at t = 5 s" in x for x in reasons), 1)
        self.assertEqual(sum(x.startswith("an earlier run crashed this once-per-process FMU (SIGSEGV in fmi2DoStep)") for x in reasons),
                         len(reasons) - 1)
        self.assertFalse(any("second instance" in x for x in reasons))

    def test_failures_on_instantiation_are_every_runs_solver_failure(self):
        for flag, message in (("crash_on_instantiate", "the FMU crashed (SIGSEGV) in fmi2Instantiate"),
                              ("instantiate_fails", "fmi2Instantiate returned no instance at t = 0 s: error: licence check failed")):
            with self.subTest(flag):
                fmu = variant_fmu(self.path(f"{flag}.fmu"), resources=(flag,))
                out = self.path(f"{flag}.h5")
                self.fly("campaign", "smoke", "--set", "campaign.variants=fmu,ndi", "--set", f"fmu.path={fmu}", "--out", out, "--quiet")
                rows = rows_by_variant(out)
                self.assertTrue(all(s == b"solver_failure" for s in rows["fmu"]["status_name"]))
                self.assertTrue(all(message in x.decode() for x in rows["fmu"]["reason"]), rows["fmu"]["reason"][0])
                self.assertFalse(any(s == b"solver_failure" for s in rows["ndi"]["status_name"]))

    # ---- threads, shards, replay, searches --------------------------------------------------------

    def test_any_thread_count_and_once_per_process(self):
        a, b = self.path("t1.h5"), self.path("t2.h5")
        args = ("campaign", "smoke", "--set", "campaign.variants=fmu,ndi", "--set", f"fmu.path={self.fmu}", "--quiet")
        self.fly(*args, "--threads", "1", "--out", a)
        self.fly(*args, "--threads", "2", "--out", b)
        same_file(self, a, b, self.tmp)
        # The test FMU refuses a second live instance when told it is once-per-process: ftcmc must
        # never make one, on 2 threads too, and the bits are the same.
        once = variant_fmu(self.path("once.fmu"), lambda x: x.replace("<CoSimulation ", '<CoSimulation canBeInstantiatedOnlyOncePerProcess="true" '),
                           resources=("only_once",))
        c = self.path("t_once.h5")
        self.fly("campaign", "smoke", "--set", "campaign.variants=fmu", "--set", f"fmu.path={once}", "--threads", "2", "--runs", "24",
                 "--out", c, "--quiet")
        d = self.path("t_once_ref.h5")
        self.fly("campaign", "smoke", "--set", "campaign.variants=fmu", "--set", f"fmu.path={self.fmu}", "--threads", "1", "--runs", "24",
                 "--out", d, "--quiet")
        assert_same_rows(self, rows_by_variant(c)["fmu"], rows_by_variant(d)["fmu"])

    def test_shards_merge_replay_and_provenance(self):
        args = ("--set", "campaign.variants=fmu,ndi", "--set", f"fmu.path={self.fmu}", "--quiet")
        whole = self.path("whole.h5")
        self.fly("campaign", "smoke", *args, "--out", whole)
        os.makedirs(self.path("first"))
        shards = fly_shards("smoke", self.path("first"), 2, *args)
        merged = self.path("merged.h5")
        self.fly("merge", "--out", merged, *shards)
        same_file(self, whole, merged, self.tmp)
        with h5py.File(whole) as f:
            with open(self.fmu, "rb") as g:
                self.assertEqual(f.attrs["fmu_sha256"].decode(), hashlib.sha256(g.read()).hexdigest())
            self.assertEqual(f.attrs["fmu_guid"].decode(), "{5f0c9d3e-ftcmc-test-law}")
            self.assertEqual(f.attrs["fmu_model_name"].decode(), "ftcmc_test_pd")
            self.assertEqual(f.attrs["fmu_generation_tool"].decode(), "ftcmc test suite (hand-written C)")
            self.assertEqual(f.attrs["fmu_path"].decode(), os.path.abspath(self.fmu))
            self.assertIn("sha256 = " + f.attrs["fmu_sha256"].decode(), f.attrs["campaign_effective"].decode())
        code, text = ftcmc("replay", whole, "--run", "5", "--variant", "fmu", "--out", self.path("replay.h5"))
        self.assertEqual(code, 0, text)
        self.assertIn("bit-identical", text)
        with h5py.File(self.path("replay.h5")) as f:
            self.assertEqual(len(f.attrs["fmu_sha256"]), 64)
        # The FMU at that path replaced by another: replay is refused, naming the hashes.
        saved = self.path("pd_saved.fmu")
        shutil.copy(self.fmu, saved)
        try:
            variant_fmu(self.fmu + ".new", lambda x: x.replace("hand-written C", "hand-written C, rebuilt"))
            os.replace(self.fmu + ".new", self.fmu)
            code, text = ftcmc("replay", whole, "--run", "5", "--variant", "fmu", "--out", self.path("replay2.h5"))
            self.assertEqual(code, 2, text)
            self.assertIn("fmu.sha256", text)
            self.assertIn("not the FMU that was flown", text)
            self.assertFalse(os.path.exists(self.path("replay2.h5")))
            # A shard flown with the other FMU does not merge with one flown with the first.
            os.makedirs(self.path("second"))
            other = fly_shards("smoke", self.path("second"), 2, *args)[1]
        finally:
            shutil.copy(saved, self.fmu)
        code, text = ftcmc("merge", "--out", self.path("mixed.h5"), shards[0], other)
        self.assertEqual(code, 2, text)
        self.assertIn("belongs to another campaign", text)
        self.assertFalse(os.path.exists(self.path("mixed.h5")))

    def test_falsify_rare_simulate_and_bench_fly_it(self):
        sets = ("--set", f"fmu.path={self.fmu}")
        out = self.path("falsify.h5")
        text = self.fly("falsify", "--campaign", "smoke", "--variant", "fmu", *sets, "--budget", "12", "--out", out, "--quiet")
        with h5py.File(out) as f:
            self.assertGreaterEqual(len(f["runs/status"]), 1)  # the PD law is falsified at once on smoke
            self.assertEqual(len(f.attrs["fmu_sha256"]), 64)
        code, text = ftcmc("replay", out, "--run", "0", "--out", self.path("falsify_run.h5"))
        self.assertEqual(code, 0, text)
        out = self.path("rare.h5")
        self.fly("rare", "--campaign", "smoke", "--variant", "fmu", *sets, "--method", "subset", "--samples-per-level", "20", "--max-levels", "2",
                 "--out", out, "--quiet")
        with h5py.File(out) as f:
            self.assertGreaterEqual(len(f["runs/status"]), 20)
        run = self.path("simulate.h5")
        self.fly("simulate", os.path.join(os.environ["FTCMC_DATA_DIR"], "scenarios", "paper.ini"), "--set", "controller.variant=fmu", *sets,
                 "--out", run)
        with h5py.File(run) as f:
            self.assertEqual(f.attrs["fmu_model_name"].decode(), "ftcmc_test_pd")
            self.assertEqual(f.attrs["status"].decode(), "ok")
        text = self.fly("bench", "--variant", "fmu", *sets, "--runs", "4")
        self.assertRegex(text, r"law fmu; its paper run: ok")
        self.assertRegex(text, r"law update \(step\(\)\)\s+\d+ ns")

    def signal_once_unpacked(self, cmd, sig, ready=lambda: True):
        """Starts cmd, waits until its FMU is unpacked (and ready() holds), sends sig, and checks that
        the unpacked folder is gone when the process has ended."""
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        unpacked = os.path.join(tempfile.gettempdir(), f"ftcmc-fmu-{p.pid}-*")
        try:
            deadline = time.time() + 60
            while time.time() < deadline and not glob.glob(os.path.join(unpacked, "binaries")):
                time.sleep(0.02)
            self.assertTrue(glob.glob(unpacked), "no unpacked folder seen")
            while time.time() < deadline and not ready():
                time.sleep(0.02)
            p.send_signal(sig)
            p.wait(60)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        self.assertEqual(glob.glob(unpacked), [])

    def test_the_unpacked_folder_goes_at_exit_and_after_sigterm(self):
        def folders():
            return set(glob.glob(os.path.join(tempfile.gettempdir(), "ftcmc-fmu-*")))
        before = folders()
        self.fly("campaign", "smoke", "--set", "campaign.variants=fmu", "--set", f"fmu.path={self.fmu}", "--runs", "2",
                 "--out", self.path("exit.h5"), "--quiet")
        self.assertEqual(folders() - before, set())
        term_fmu = self.path("term.fmu")
        shutil.copy(self.fmu, term_fmu)
        args = ["campaign", "paper_robustness", "--set", "campaign.variants=fmu", "--set", f"fmu.path={term_fmu}", "--runs", "1500",
                "--out", self.path("term.h5"), "--quiet"]
        journal = self.path("term.h5.journal")
        # some runs recorded, many to go
        self.signal_once_unpacked([CLI, *args], signal.SIGTERM, lambda: os.path.exists(journal) and os.path.getsize(journal) > 65536)
        # The interrupted campaign resumes with its FMU, not with another one at the same path.
        shutil.copy(term_fmu, term_fmu + ".saved")
        variant_fmu(term_fmu + ".new", lambda x: x.replace("hand-written C", "hand-written C, rebuilt"))
        os.replace(term_fmu + ".new", term_fmu)
        code, text = ftcmc(*args, "--resume")
        self.assertEqual(code, 2, text)
        self.assertIn("another FMU at fmu.path", text)
        os.replace(term_fmu + ".saved", term_fmu)
        self.fly(*args, "--resume")
        with h5py.File(self.path("term.h5")) as f:
            self.assertEqual(f.attrs["complete"].decode(), "1")
            self.assertEqual(len(f["runs/status"]), 1500)
        # A signal in another command (simulate) removes the unpacked folder too.
        self.signal_once_unpacked([CLI, "simulate", os.path.join(os.environ["FTCMC_DATA_DIR"], "scenarios", "paper.ini"), "--set",
                                   "controller.variant=fmu", "--set", f"fmu.path={self.fmu}", "--set", "simulation.duration=3000",
                                   "--set", "simulation.log=none", "--out", self.path("long_run.h5")], signal.SIGHUP)

    def test_the_docs_list_every_signal(self):
        with open(DOCS, encoding="utf-8") as f:
            doc = f.read()
        code, text = ftcmc("controllers")
        self.assertEqual(code, 0, text)
        self.assertIn("fmu", text)
        names = re.findall(r'name="([A-Za-z_0-9]+)"', zipfile.ZipFile(FMU).read("modelDescription.xml").decode())
        for n in [n for n in names if not n.startswith(("kp", "kd", "error_at", "crash_at", "fatal_at"))] + \
                 ["throttle_cmd", "fault_est_e_rad", "gyro_fault_est_r_rad_s"]:
            self.assertTrue(f"`{n}`" in doc, f"docs/controller.md does not list `{n}`")


if __name__ == "__main__":
    unittest.main()
