"""The Python module against the CLI: the same bits for the same scenario, point and noise; laws in
Python; bad input as exceptions with the CLI's messages; Ctrl-C; the file reader.

Run by ctest (python.module) with PYTHONPATH holding build/python and examples/python, and
FTCMC_CLI / FTCMC_PD_CLI the CLIs (the stock one and the one with the C++ PD law).
"""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import h5py
import numpy as np
import pytest

import ftcmc
import pd_law

CLI = os.environ["FTCMC_CLI"]
PD_CLI = os.environ["FTCMC_PD_CLI"]
METRICS = list(ftcmc.METRICS)
FLOWN = [m for m in METRICS if m != "wall_time"]  # the one metric that differs between repeats

ftcmc.register_law("pypd", pd_law.PdLaw)


def same(a, b):
    return np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float), equal_nan=True)


@pytest.fixture(scope="module")
def smoke_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("smoke") / "smoke.h5"
    subprocess.run([CLI, "campaign", "smoke", "--out", str(out), "--quiet"], check=True)
    return str(out)


# ---- simulate ------------------------------------------------------------------------------------

def test_simulate_is_the_cli_bit_for_bit(tmp_path):
    out = tmp_path / "paper.h5"
    subprocess.run([CLI, "simulate", "paper", "--out", str(out), "--quiet"], check=True)
    run = ftcmc.simulate("paper")
    assert run.status == "ok" and run.variant == "ndi_rbf_ndo"
    with h5py.File(out) as f:
        for m in FLOWN:
            assert same(f["metrics/" + m][0], run.metrics[m]), m
        h = run.history
        assert h.sizes["time"] == f["timeseries/time"].shape[0] == 12001
        for name in f["timeseries"]:
            if name == "time":
                assert same(f["timeseries/time"][()], h.time.values)
                continue
            assert same(f["timeseries/" + name][()], h[name].values), name
            assert h[name].attrs["units"] == f["timeseries/" + name].attrs["units"].decode() if isinstance(
                f["timeseries/" + name].attrs["units"], bytes) else f["timeseries/" + name].attrs["units"]
            assert h[name].attrs["long_name"]
    assert run.units["att_rms_phi"] == "rad" and run.units["airspeed_min"] == "m/s"


def test_simulate_variant_seed_and_sets():
    a = ftcmc.simulate("paper", variant="ndi", set={"simulation.duration": 70}, history=False)
    assert a.variant == "ndi" and a.history is None and a.t_end > 0
    b = ftcmc.simulate("paper", variant="ndi", set={"simulation.duration": 70}, seed=2, history=False)
    c = ftcmc.simulate("paper", variant="ndi", set={"simulation.duration": 70}, seed=2, history=False)
    assert same(b.metrics["att_rms_phi"], c.metrics["att_rms_phi"])
    assert not same(a.metrics["att_max_phi"], b.metrics["att_max_phi"])  # another noise seed


def test_simulate_history_is_a_view_not_a_copy():
    run = ftcmc.simulate("paper", set={"controller.variant": "ndi"})
    v = run.history.phi.values
    assert v.base is not None  # the module's buffer, handed over without a copy
    assert not v.flags.owndata


# ---- evaluate ------------------------------------------------------------------------------------

def test_evaluate_gives_the_campaign_rows_bit_for_bit(smoke_file):
    c = ftcmc.Campaign("smoke")
    u = c.design()
    with h5py.File(smoke_file) as f:
        variant = f["runs/variant"][()]
        run = f["runs/run"][()]
        for vi, name in enumerate(c.variants):
            y = c.evaluate(u, name, outputs=METRICS, space="u", noise=0, threads=2)
            rows = np.nonzero(variant == vi)[0]
            assert list(run[rows]) == list(range(c.runs))
            for j, m in enumerate(METRICS):
                if m != "wall_time":
                    assert same(f["runs/" + m][()][rows], y[:, j]), (name, m)
            # the same points as values: the same bits
            yv = c.evaluate(c.values(u), name, outputs=FLOWN, noise=0, threads=1)
            assert same(yv, y[:, [METRICS.index(m) for m in FLOWN]])


def test_spaces_and_coordinates_round_trip():
    c = ftcmc.Campaign("falsify_hard")
    x = c.sample(50, seed=3)
    u = c.coordinates(x)
    assert ((u >= 0) & (u < 1)).all()
    assert np.array_equal(c.values(u), x)  # exact: the u found flies the value given
    from scipy.stats import norm
    z = norm.ppf(u)
    uz = c._c.from_normal(np.ascontiguousarray(z))
    assert np.allclose(uz, u, rtol=0, atol=1e-12)


def test_noise_modes():
    c = ftcmc.Campaign("falsify_hard", set={"wind.gusts": "true"})
    x = np.repeat(c.sample(1, seed=1), 3, axis=0)
    fixed = c.evaluate(x, outputs="att_rms_phi", noise=("fixed", 5))
    assert fixed[0] == fixed[1] == fixed[2]
    per_point = c.evaluate(x, outputs="att_rms_phi", noise=5)
    assert per_point[0] == fixed[0] and per_point[1] != per_point[0]
    arr = c.evaluate(x, outputs="att_rms_phi", noise=np.array([6, 5, 7]))
    assert arr[0] == per_point[1] and arr[1] == per_point[0] and arr[2] == per_point[2]
    f1 = c.evaluate(x[:1], outputs="att_rms_phi", noise="fresh")
    f2 = c.evaluate(x[:1], outputs="att_rms_phi", noise="fresh")
    assert f1[0] != f2[0]  # streams this object had not used: 8, then 9


def test_evaluate_is_the_same_for_any_thread_count():
    c = ftcmc.Campaign("falsify_hard")
    x = c.sample(12, seed=4)
    one = c.evaluate(x, outputs=FLOWN, threads=1)
    two = c.evaluate(x, outputs=FLOWN, threads=2)
    assert same(one, two)


def test_full_result_dataset():
    c = ftcmc.Campaign("smoke")
    ds = c.evaluate(c.design(3), "ndi", space="u", full=True)
    assert ds.sizes["point"] == 3
    assert ds.safety_margin.attrs["units"] == "1" and ds.airspeed_min.attrs["units"] == "m/s"
    assert set(ds.status.values) <= set(ftcmc.STATUS_NAMES)
    assert ds["faults.aileron.bias_deg"].attrs["units"] == "deg"
    assert list(ds.stream.values) == [0, 1, 2]


def test_evaluate_releases_the_gil():
    c = ftcmc.Campaign("falsify_hard")
    x = c.sample(8, seed=5)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)
    t = threading.Thread(target=count)
    t.start()
    t0 = time.monotonic()
    c.evaluate(x, threads=1)
    t1 = time.monotonic()
    done.set()
    t.join()
    during = [s for s in ticks if t0 < s < t1]
    # a thread holding the GIL for the whole call would leave none
    assert len(during) > 0.2 * (t1 - t0) / 0.001 * 0.1, (len(during), t1 - t0)


# ---- bad input -----------------------------------------------------------------------------------

def test_bad_input_raises_with_the_clis_message(tmp_path):
    with pytest.raises(ftcmc.InputError, match="no_such.key"):
        ftcmc.simulate("paper", set={"no_such.key": 1})
    with pytest.raises(ValueError, match="controller.variant"):
        ftcmc.simulate("paper", variant="nope")
    with pytest.raises(FileNotFoundError):
        ftcmc.simulate(str(tmp_path / "none.ini"))
    with pytest.raises(FileNotFoundError):
        ftcmc.Campaign(str(tmp_path / "none.ini"))
    bad = tmp_path / "bad.ini"
    paper = os.path.join(os.environ["FTCMC_DATA_DIR"], "scenarios", "paper.ini")
    bad.write_text(f"[campaign]\nscenario = {paper}\nruns = 4\nseed = 1\ndesign = mc\nvariants = ndi\n[dispersions]\nfaults.elevator.loe = uniform(0, 2, 3)\n")
    with pytest.raises(ftcmc.InputError, match=r"bad.ini:8: .*faults.elevator.loe.*2 numbers"):
        ftcmc.Campaign(str(bad))
    c = ftcmc.Campaign("smoke")
    x = c.values(c.design(2))
    with pytest.raises(ValueError, match=r"faults.elevator.loe.*outside"):
        c.evaluate(np.array([[0.9, 0, 0, 0, 40.0]]))  # loe in uniform(0, 0.8)
    with pytest.raises(ValueError, match="finite"):
        c.evaluate(np.array([[np.nan, 0, 0, 0, 40.0]]))
    with pytest.raises(ValueError, match=r"shape \(n, 5\)"):
        c.evaluate(x[:, :4])
    with pytest.raises(TypeError, match="dtype"):
        c.evaluate(x.astype(complex))
    with pytest.raises(TypeError, match="dtype"):
        c.evaluate([["a", 1, 2, 3, 4]])
    with pytest.raises(ValueError, match="not a registered control law"):
        c.evaluate(x, "nope")
    with pytest.raises(KeyError, match="safety"):
        c.evaluate(x, outputs=("safety",))
    with pytest.raises(ValueError, match=r"outside \[0, 1\)"):
        c.evaluate(np.array([[0.5, 0.5, 0.5, 0.5, 1.0]]), space="u")
    with pytest.raises(ValueError, match="space"):
        c.evaluate(x, space="z")
    with pytest.raises(ValueError, match="noise"):
        c.evaluate(x, noise=-1)
    with pytest.raises(ValueError, match="not a value"):
        c.coordinates(np.array([[0.1, 0, 0, 0.5, 40.0]]))  # a choice takes 0 (none) or 1 (drain_blocked)


def test_a_law_that_raises_fails_its_run_not_the_campaign():
    class Broken(ftcmc.Law):
        def step(self, x):
            if x[0] > 1.0:
                raise ValueError("the law's own bug")
            c = self.context
            return np.array([c["trim_delta_e_rad"], c["trim_delta_a_rad"], c["trim_delta_r_rad"]])

    class Wrong(ftcmc.Law):
        def step(self, x):
            return np.zeros(5)
    ftcmc.register_law("broken", Broken)
    ftcmc.register_law("wrong", Wrong)
    r = ftcmc.simulate("paper", variant="broken")
    assert r.status == "solver_failure" and "the law's own bug" in r.reason and "t = 1.005" in r.reason
    r = ftcmc.simulate("paper", variant="wrong")
    assert r.status == "solver_failure" and "5 numbers" in r.reason
    with pytest.raises(ValueError, match="ftcmc's"):
        ftcmc.register_law("ndi", Broken)
    with pytest.raises(TypeError):
        ftcmc.register_law("x", object)


def test_ctrl_c_stops_evaluate_within_a_second(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(textwrap.dedent("""
        import sys, time, ftcmc
        c = ftcmc.Campaign("falsify_hard", set={"simulation.duration": 120})
        x = c.sample(2000, seed=1)  # about 10 s in lockstep: the SIGINT lands well inside
        print("flying", flush=True)
        try:
            c.evaluate(x, threads=2)
        except KeyboardInterrupt:
            print("interrupted", time.monotonic(), flush=True)
            sys.exit(7)
    """))
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, env=os.environ)
    assert p.stdout.readline().strip() == "flying"
    time.sleep(1.5)
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    t1 = time.monotonic()
    assert p.returncode == 7, out
    word, when = out.split()
    assert word == "interrupted" and float(when) - t0 < 1.0 and t1 - t0 < 3.0


# ---- laws in Python ------------------------------------------------------------------------------

def test_python_pd_law_flies_the_same_bits_as_the_cpp_one(tmp_path):
    out = tmp_path / "pd.h5"
    subprocess.run([PD_CLI, "simulate", "paper", "--set", "controller.variant=pd", "--out", str(out), "--quiet"], check=True)
    run = ftcmc.simulate("paper", variant="pypd")
    assert run.status == "ok"
    with h5py.File(out) as f:
        for m in FLOWN:
            assert same(f["metrics/" + m][0], run.metrics[m]), m
        for name in run.history.data_vars:
            assert same(f["timeseries/" + name][()], run.history[name].values), name
    assert "pd_law.PdLaw" in run.provenance["python_law_pypd"] and "SHA-256" in run.provenance["python_law_pypd"]


def test_python_law_in_a_campaign_beside_the_shipped_laws(tmp_path):
    out = tmp_path / "c.h5"
    sets = {"campaign.variants": "pypd, ndi", "dispersions.pypd.kp": "uniform(60, 140)", "campaign.runs": 6}
    ftcmc.run_campaign("smoke", out, set=sets)
    ds = ftcmc.open(out)
    assert list(ds.variant.values) == ["pypd", "ndi"] and ds.sizes["run"] == 6
    assert ds["pypd.kp"].attrs["units"] == "1/s^2"
    assert "pd_law.PdLaw" in ds.attrs["python_law_pypd"]
    # the campaign's rows are evaluate's, for the Python law too
    c = ftcmc.Campaign("smoke", set=sets)
    y = c.evaluate(c.design(), "pypd", outputs=FLOWN, space="u")
    for j, m in enumerate(FLOWN):
        assert same(ds[m].sel(variant="pypd").values, y[:, j]), m


# ---- reading files -------------------------------------------------------------------------------

def test_open_and_history(smoke_file):
    ds = ftcmc.open(smoke_file)
    assert dict(ds.sizes) == {"run": 8, "variant": 2}
    assert list(ds.variant.values) == ["ndi", "ndi_rbf_ndo"]
    assert ds.safety_margin.attrs["units"] == "1" and ds.safety_margin.attrs["long_name"]
    assert ds["faults.aileron.bias_deg"].attrs["units"] == "deg"
    assert set(ds.status.values.ravel()) <= set(ftcmc.STATUS_NAMES)
    with h5py.File(smoke_file) as f:
        run, var = f["runs/run"][()], f["runs/variant"][()]
        sm = f["runs/safety_margin"][()]
        for r, v, x in zip(run, var, sm):
            assert same(ds.safety_margin.values[r, v], x)
        df = ftcmc.open(smoke_file).to_dataframe()
        assert len(df) == 16 and "status" in df.columns
        rows = ftcmc.open(smoke_file, grid=False)
        assert rows.sizes["row"] == 16 and same(rows.safety_margin.values, sm)
        # a stored history
        i = 0
        r, v = int(f["timeseries/index_run"][i]), int(f["timeseries/index_variant"][i])
        n = int(f["timeseries/length"][i])
        h = ftcmc.history(smoke_file, r, ds.variant.values[v])
        assert h.sizes["time"] == n
        assert same(h.phi.values, f["timeseries/phi"][i, :n]) and h.phi.attrs["units"] == "rad"
        kept = set(zip(f["timeseries/index_run"][()].tolist(), f["timeseries/index_variant"][()].tolist()))
    missing = [(r, v) for r in range(8) for v in range(2) if (r, v) not in kept]
    assert missing  # smoke keeps failures and runs 0, 1
    with pytest.raises(KeyError, match="keeps no history"):
        ftcmc.history(smoke_file, missing[0][0], ds.variant.values[missing[0][1]])
    with pytest.raises(FileNotFoundError):
        ftcmc.open(smoke_file + ".none")


def test_history_of_a_run_file(tmp_path):
    out = tmp_path / "run.h5"
    subprocess.run([CLI, "simulate", "paper", "--out", str(out), "--quiet"], check=True)
    h = ftcmc.history(str(out))
    assert h.sizes["time"] == 12001 and h.theta.attrs["units"] == "rad"


def test_replay_of_a_campaign_run_is_its_row(smoke_file):
    c = ftcmc.Campaign("smoke")
    ds = ftcmc.open(smoke_file)
    with h5py.File(smoke_file) as f:
        r, v = int(f["timeseries/index_run"][0]), int(f["timeseries/index_variant"][0])
    law = str(ds.variant.values[v])
    run = c.replay(r, law)
    for m in FLOWN:
        assert same(ds[m].values[r, v], run.metrics[m]), m
    assert run.status == ds.status.values[r, v]
    stored = ftcmc.history(smoke_file, r, law)  # 20 Hz, float32
    full = run.history                          # 200 Hz, the whole run
    every = 10
    n = stored.sizes["time"]
    assert same(stored.time.values, full.time.values[::every][:n].astype(np.float32))
    assert same(stored.phi.values, full.phi.values[::every][:n].astype(np.float32))
    with pytest.raises(ValueError, match="does not fly"):
        c.replay(0, "indi")
    with pytest.raises(ValueError, match="not in 0..7"):
        c.replay(8, "ndi")


def test_registering_a_law_while_another_thread_flies_waits_for_the_flight():
    x = ftcmc.Campaign("falsify_hard").sample(6, seed=2)
    flying = threading.Event()
    steps = [0]

    class Slow(pd_law.PdLaw):
        def step(self, x):
            steps[0] += 1
            flying.set()
            return super().step(x)
    ftcmc.register_law("slowpd", Slow)
    c = ftcmc.Campaign("falsify_hard")
    res = {}
    t = threading.Thread(target=lambda: res.setdefault("y", c.evaluate(x, "slowpd", threads=2)))
    t.start()
    assert flying.wait(30)

    class Late(ftcmc.Law):
        def step(self, x):
            return np.zeros(3)
    ftcmc.register_law("late", Late)  # the registry changes only once the flight is done
    at_registration = steps[0]
    t.join()
    assert steps[0] == at_registration > 1000  # no step of the flight came after the registration
    assert "late" in [law["name"] for law in ftcmc.controllers()]
    assert same(res["y"], c.evaluate(x, "slowpd", threads=1))


def test_a_law_registered_again_flies_as_it_is_now_in_a_campaign_read_before():
    class A(ftcmc.Law):
        def step(self, x):
            c = self.context
            return np.array([c["trim_delta_e_rad"], c["trim_delta_a_rad"], c["trim_delta_r_rad"]])
    ftcmc.register_law("again", A)
    c = ftcmc.Campaign("smoke")
    first = c.evaluate(c.design(2), "again", space="u", outputs="t_end")

    class B(ftcmc.Law):
        def step(self, x):
            raise ValueError("B")
    ftcmc.register_law("again", B)
    with pytest.warns(RuntimeWarning, match="error of the Python law"):
        second = c.evaluate(c.design(2), "again", space="u", outputs="t_end", full=True)
    assert list(second.status.values) == ["solver_failure"] * 2 and "B" in second.reason.values[0]
    assert not same(first, second.t_end.values)


def test_errors_in_a_laws_init_and_ctrl_c_inside_a_law():
    class BadInit(ftcmc.Law):
        def __init__(self, context, settings):
            raise RuntimeError("no gains")

        def step(self, x):
            return np.zeros(3)

    class Interrupting(ftcmc.Law):
        def step(self, x):
            raise KeyboardInterrupt
    ftcmc.register_law("badinit", BadInit)
    ftcmc.register_law("interrupting", Interrupting)
    r = ftcmc.simulate("paper", variant="badinit")
    assert r.status == "solver_failure" and "no gains" in r.reason and np.isnan(r.metrics["safety_margin"])
    c = ftcmc.Campaign("smoke")
    with pytest.warns(RuntimeWarning, match="error of the Python law"):
        y = c.evaluate(c.design(2), "badinit", space="u")
    assert np.isnan(y).all() or (y <= 0).all()
    with pytest.raises(KeyboardInterrupt):
        c.evaluate(c.design(4), "interrupting", space="u", threads=2)
    with pytest.raises(KeyboardInterrupt):
        ftcmc.simulate("paper", variant="interrupting")
    # nothing stale: the next calls fly normally
    assert c.evaluate(c.design(2), "ndi", space="u").shape == (2, 1)
    assert ftcmc.simulate("paper", variant="ndi", history=False).variant == "ndi"


def test_ftcmc_cannot_be_called_from_inside_a_law():
    class Nested(ftcmc.Law):
        def step(self, x):
            ftcmc.simulate("paper")
            return np.zeros(3)
    ftcmc.register_law("nested", Nested)
    r = ftcmc.simulate("paper", variant="nested")
    assert r.status == "solver_failure" and "inside a Python law" in r.reason


def test_coordinates_of_every_kind_round_trip(kinds_campaign):
    c = ftcmc.Campaign(kinds_campaign(runs=64, design="lhs"))
    x = c.values(c.design())
    u = c.coordinates(x)
    assert np.array_equal(c.values(u), x)
    assert c.bounds()[4] == (0.0, 2.0) and c.bounds()[5] == (0.0, 2.0)
    with pytest.raises(ftcmc.InputError, match=r"kinds.ini:\d+: .*icing.onset.*not the constant"):
        c.coordinates(np.array([[0.1, 0, 13, 0.8, 0, 0, 31.0]]))


def test_a_rows_values_fly_again_nan_for_a_mode_not_drawn(tmp_path):
    out = tmp_path / "fm.h5"
    subprocess.run([CLI, "campaign", "fault_modes", "--runs", "12", "--set", "campaign.variants=ndi",
                    "--set", "output.histories=none", "--out", str(out), "--quiet"], check=True)
    c = ftcmc.Campaign("fault_modes", set={"campaign.runs": 12, "campaign.variants": "ndi", "output.histories": "none"})
    ds = ftcmc.open(out)
    x = np.stack([ds[k].values[:, 0] for k in c.keys], axis=1)
    assert np.isnan(x).any()  # parameters of modes the runs did not draw
    y = c.evaluate(x, "ndi", outputs=FLOWN, noise=0)
    for j, m in enumerate(FLOWN):
        assert same(ds[m].values[:, 0], y[:, j]), m


def test_open_a_search_file_as_rows(tmp_path):
    out = tmp_path / "f.h5"
    subprocess.run([CLI, "falsify", "smoke", "--variant", "ndi", "--budget", "10", "--out", str(out), "--quiet"], check=True,
                   capture_output=True)
    ds = ftcmc.open(out)
    with h5py.File(out) as f:
        n = f["runs/run"].shape[0]  # falsify stops at its first counterexample
    assert "row" in ds.dims and ds.sizes["row"] == n >= 1 and set(ds.variant.values) == {"ndi"}
    assert all("units" in ds[v].attrs and "long_name" in ds[v].attrs for v in list(ds.data_vars) + list(ds.coords))


def test_ctrl_c_in_run_campaign_keeps_the_completed_runs_and_resume_finishes(tmp_path):
    out = tmp_path / "long.h5"
    sets = {"campaign.variants": "ndi_rbf_ndo"}
    script = tmp_path / "campaign.py"
    script.write_text(textwrap.dedent(f"""
        import sys, ftcmc
        print("started", flush=True)
        try:
            ftcmc.run_campaign("falsify_hard", {str(out)!r}, runs=1500, set={sets!r}, threads=2)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(7)
    """))
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, env=os.environ)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.5)  # inside the campaign: its 1500 runs take about 4 s on this machine's 2 cores (SIMD lockstep)
    p.send_signal(signal.SIGINT)
    stdout, _ = p.communicate(timeout=60)
    assert p.returncode == 7 and "interrupted" in stdout
    partial = ftcmc.open(out, grid=False)  # the completed runs, in a file marked incomplete
    assert partial.attrs["complete"] == "0" and 0 < partial.sizes["row"] < 1500, partial.sizes
    ftcmc.run_campaign("falsify_hard", out, runs=1500, set=sets, resume=True)
    resumed = ftcmc.open(out)
    assert resumed.sizes["run"] == 1500 and resumed.attrs["complete"] == "1"
    whole = tmp_path / "whole.h5"
    subprocess.run([CLI, "campaign", "falsify_hard", "--runs", "1500", "--set", "campaign.variants=ndi_rbf_ndo", "--out", str(whole),
                    "--quiet"], check=True)
    straight = ftcmc.open(whole)
    for m in FLOWN:
        assert same(resumed[m].values, straight[m].values), m
