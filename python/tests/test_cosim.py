"""The package against the command line and closed forms.

test_faulty (units/test_faulty) is the workhorse: with its input u held at a
constant, y(t) = (1 + u) t exactly (the integral of 1 + u from 0, its
documented output) and z = gain * u + offset, so every number below has a
closed form. The E6 engine is compared with the `cosim` binary bit for bit.
"""

import math
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import cosim
from conftest import faulty_scenario, line_of


def cli_run(cosim_bin, scenario, out, *args):
    r = subprocess.run([str(cosim_bin), "run", str(scenario), "--out", str(out), *args], capture_output=True, text=True)
    return r.returncode, r.stderr


def test_e6_coupled_equals_the_cli_run_bit_for_bit(e6, tmp_path, cosim_bin):
    r = cosim.run(e6, out=tmp_path / "py")
    code, err = cli_run(cosim_bin, e6, tmp_path / "cli")
    assert code == 0, err
    assert r.status == "completed" and r.exit_code == 0
    # The same library run, the same file, byte for byte.
    assert (tmp_path / "py/results.csv").read_bytes() == (tmp_path / "cli/results.csv").read_bytes()
    # And the arrays hold exactly the numbers of the file (numpy's own parser on the CLI's file).
    cli = np.genfromtxt(tmp_path / "cli/results.csv", delimiter=",", names=True, deletechars="", dtype=np.float64)
    assert set(r.results) == set(cli.dtype.names)
    types = dict(zip(r.summary["results"]["columns"], r.summary["results"]["types"]))
    for name in cli.dtype.names:
        want = {"Real": np.float64, "Integer": np.int64, "Enumeration": np.int64, "Boolean": np.bool_}[types.get(name, "Real")]
        assert r.results[name].dtype == want, name
        assert np.array_equal(r.results[name], cli[name]), name
    # 1800 rpm is 2 pi 1800 / 60 = 188.4956 rad/s, the speed the scenario's
    # load holds on average (measured mean 188.49536, 2.0e-4 rad/s below).
    assert abs(r.results["crank.omega"].mean() - 2 * math.pi * 30) < 6e-4
    # The engine section is the report's, as after `cosim run`.
    assert r.engine is not None and r.engine == __import__("json").loads((tmp_path / "cli/summary.json").read_text())["engine"]
    df = r.to_pandas()
    assert df.index.name == "time" and np.array_equal(df["crank.omega"].to_numpy(), cli["crank.omega"])


def test_overrides_reach_the_units_as_with_set(tmp_path, fmus, cosim_bin):
    s = faulty_scenario(tmp_path, fmus, stop=1.0, step=0.125, parameters="gain = 2.0")
    r = cosim.run(s, out=tmp_path / "py", set={"f.u": 0.5, "f.offset": 3.25}, stop=0.5)
    t, y, z = r.results["time"], r.results["f.y"], r.results["f.z"]
    # Closed forms: y = (1 + u) t, z = gain u + offset = 2 * 0.5 + 3.25; binary fractions, so exact.
    assert t[-1] == 0.5 and np.array_equal(y, 1.5 * t) and np.all(z == 4.25)
    code, err = cli_run(cosim_bin, s, tmp_path / "cli", "--set", "f.u=0.5", "--set", "f.offset=3.25", "--stop", "0.5")
    assert code == 0, err
    assert (tmp_path / "py/results.csv").read_bytes() == (tmp_path / "cli/results.csv").read_bytes()
    # The same variant built as data, saved elsewhere (the FMU path moves with it).
    sc = cosim.Scenario.load(s).set({"f.u": 0.5}, f__offset=3.25)
    sc.simulation["stop_time"] = 0.5
    saved = sc.save(tmp_path / "elsewhere/deeper/variant.toml")
    r2 = cosim.run(saved, out=tmp_path / "saved")
    assert (tmp_path / "saved/results.csv").read_bytes() == (tmp_path / "py/results.csv").read_bytes()
    assert cosim.Scenario.load(saved).unit("f")["parameters"] == {"gain": 2.0, "u": 0.5, "offset": 3.25}
    # A Scenario object runs directly, into a temporary folder kept while the Run lives.
    r3 = cosim.run(sc)
    assert np.array_equal(r3.results["f.y"], y) and r3.out.is_dir()
    folder = r3.out
    del r3
    assert not folder.exists()


def test_a_bad_scenario_raises_scenario_error_naming_the_line(tmp_path, fmus):
    s = faulty_scenario(tmp_path, fmus, parameters="offset = 1.0")
    text = s.read_text().replace("step = 0.01", "step = 0.01\nstepsize = 0.01")
    s.write_text(text)
    with pytest.raises(cosim.ScenarioError) as e:
        cosim.run(s)
    assert f"{s}:{line_of(text, '^stepsize')}" in str(e.value) and "stepsize" in str(e.value)
    assert e.value.exit_code == 2
    with pytest.raises(cosim.ScenarioError, match="no_such_variable"):
        cosim.run(faulty_scenario(tmp_path, fmus, name="ok.toml"), set={"f.no_such_variable": 1.0})
    with pytest.raises(cosim.ScenarioError, match="stepsize"):
        cosim.check(s)
    with pytest.raises(cosim.ScenarioError) as e:
        cosim.Scenario.load(tmp_path / "missing.toml")
    assert "missing.toml" in str(e.value)


def test_a_failing_unit_raises_simulation_error_with_partial_results(tmp_path, fmus, cosim_bin):
    s = faulty_scenario(tmp_path, fmus, stop=1.0, step=0.125, parameters="error_time = 0.3")
    with pytest.raises(cosim.SimulationError) as e:
        cosim.run(s, out=tmp_path / "out")
    r = e.value.run
    assert e.value.exit_code == 1 and r.status == "failed" and r.exit_code == 1
    assert "fmi2DoStep" in str(e.value) and r.summary["failure"]["unit"] == "f"
    # The steps up to the failing one (0.25 -> 0.375 passes 0.3) were recorded: y = t.
    t = r.results["time"]
    assert list(t) == [0.0, 0.125, 0.25] and np.array_equal(r.results["f.y"], t)
    # As the command line writes them.
    code, err = cli_run(cosim_bin, s, tmp_path / "cli")
    assert code == 1 and (tmp_path / "cli/results.csv").read_bytes() == (tmp_path / "out/results.csv").read_bytes()


def test_an_isolated_unit_runs_in_the_package_host_bit_identical(tmp_path, fmus):
    s = faulty_scenario(tmp_path, fmus, stop=0.5, step=0.125, parameters="gain = 2.0\nu = 0.25")
    local = cosim.run(s, out=tmp_path / "local")
    results = {}

    def isolated():
        # On a thread that ends after the run: the host's death signal is tied
        # to the spawning thread (PR_SET_PDEATHSIG), which lives as long as the run.
        results["r"] = cosim.run(s, out=tmp_path / "isolated", isolate_all=True)

    th = threading.Thread(target=isolated)
    th.start()
    th.join()
    r = results["r"]
    assert r.summary["instances"]["f"]["isolated"] is True
    assert (tmp_path / "isolated/results.csv").read_bytes() == (tmp_path / "local/results.csv").read_bytes()
    # A segfault in the isolated unit fails the run; this Python process lives on.
    crash = faulty_scenario(tmp_path, fmus, stop=0.5, step=0.125, parameters='crash_time = 0.2\ncrash_kind = "segfault"', name="crash.toml")
    with pytest.raises(cosim.SimulationError) as e:
        cosim.run(crash, isolate_all=True)
    assert e.value.run.summary["failure"]["crash"]["signal"] == "SIGSEGV"
    assert list(e.value.run.results["time"]) == [0.0, 0.125]


def test_sigint_to_the_process_interrupts_the_run_with_partial_results(tmp_path, fmus):
    # 0.01 s of sleep per step, 1000 steps: 10 s unless interrupted.
    s = faulty_scenario(tmp_path, fmus, stop=10.0, step=0.01, parameters="step_delay = 0.01")
    # Python's own Ctrl-C handler, which a process started in the background by a
    # non-interactive shell lacks (it inherits SIGINT ignored, and Python then
    # installs none): the test is of the package under an interactive Python.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    started = time.monotonic()
    timer.start()
    try:
        with pytest.raises(cosim.Interrupted) as e:
            cosim.run(s, out=tmp_path / "out", progress=False)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    took = time.monotonic() - started
    r = e.value.run
    assert isinstance(e.value, KeyboardInterrupt) and r.status == "interrupted"
    assert r.summary["interrupted_by"]["signal"] == "SIGINT"
    t = r.results["time"]
    # Ended at a communication point after about 1 s of the 10 s run (measured ~1.1 s wall).
    assert 0 < t[-1] < 5.0 and took < 5.0
    assert t[-1] == r.summary["stop_time"] and np.allclose(r.results["f.y"], t, rtol=0, atol=1e-12)


def test_two_point_local_sweep(tmp_path, fmus):
    s = faulty_scenario(tmp_path, fmus, stop=0.5, step=0.125)
    study = cosim.sweep(s, vary={"f.u": [0.0, 1.0]}, out=tmp_path / "study", jobs=2, progress=False)
    assert [p.state for p in study.points] == ["ok", "ok"] and study.exit_code == 0
    assert [p.settings for p in study.points] == [["f.u=0.0"], ["f.u=1.0"]]
    for p, u in zip(study.points, [0.0, 1.0]):
        t = p.results["time"]
        assert t[-1] == 0.5 and np.array_equal(p.results["f.y"], (1 + u) * t)  # y = (1 + u) t
    with pytest.raises(cosim.ScenarioError, match="no_such"):
        cosim.sweep(s, vary={"f.no_such": [1, 2]}, out=tmp_path / "bad", progress=False)


def test_check_gives_the_plan_and_inspect_the_variables(e6, fmus):
    plan = cosim.check(e6)
    assert [u["name"] for u in plan["units"]] == ["combustion", "crank", "bearing_front", "bearing_rear", "skirt", "ring"]
    assert {"from": "crank.theta", "to": "combustion.theta"} in plan["connections"]
    assert {"force": "bearing_front", "motion": "crank"} in plan["couplings"]
    assert "propagation order" in str(plan)
    d = cosim.inspect(fmus / "test_faulty.fmu")
    y = next(v for v in d["variables"] if v["name"] == "y")
    assert (y["causality"], y["type"]) == ("output", "Real") and d["fmi_version"] == "2.0"
    assert d["co_simulation"]["can_get_and_set_fmu_state"] in (True, False)
    with pytest.raises(cosim.ScenarioError):
        cosim.inspect(fmus / "missing.fmu")


def test_the_package_cosim_command_is_the_cli(tmp_path, fmus):
    s = faulty_scenario(tmp_path, fmus, stop=0.25, step=0.125)
    from cosim._commands import cosim_command

    r = subprocess.run([cosim_command(), "run", str(s), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert cosim.Run.load(tmp_path / "o").results["f.y"][-1] == 0.25
    r = subprocess.run([cosim_command(), "check", str(tmp_path / "missing.toml")], capture_output=True, text=True)
    assert r.returncode == 2 and "missing.toml" in r.stderr
