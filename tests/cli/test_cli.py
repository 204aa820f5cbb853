"""The command line: results on good input; one line on stderr and status 2 on bad input.

The cases of bad input run ``main(argv)`` in this process (tests/cli/in_process.py: no interpreter
start-up per case, about a second of imports each); the runs that produce files, a fresh process's
stderr on bad input (``test_bad_input_in_a_fresh_process``), the file-size limit and Ctrl-C run
``python -m passive_last_joint`` in a subprocess.
"""

import subprocess
import sys
from types import SimpleNamespace

import pytest
from in_process import run_in_process   # tests/cli/in_process.py


def run(*args):
    return subprocess.run([sys.executable, "-m", "passive_last_joint", *args], capture_output=True, text=True)


def run_main(*args):
    """``main(args)`` in this process, as ``run``'s result (``returncode``, ``stdout``, ``stderr``); no warning."""
    status, out, err, caught = run_in_process(list(args))
    assert not caught, caught
    return SimpleNamespace(returncode=status, stdout=out, stderr=err)


def test_plan_paper_case():
    r = run("plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1")
    assert r.returncode == 0, r.stderr
    assert "min |rho| =" in r.stdout


@pytest.mark.parametrize("args", [
    ["plan", "--start", "0.5,1", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1"],
    ["plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "0", "--xi", "-0.1,-0.1"],
    ["plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "ten", "--xi", "-0.1,-0.1"],
    ["plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,nan"],
    ["plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1", "--K", "0"],
    ["plan", "--start", "0,0,0", "--goal", "1,0,0", "--T", "2", "--xi", "-0.1,-0.1"],   # straight line
    ["plan", "--start", "0,0,0", "--goal", "1,1,0", "--T", "2"],                        # --xi missing
    ["nonsense"],
    [],
])
def test_bad_input_one_line_status_2(args):
    r = run_main(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.parametrize("args", [
    ["nonsense"],                                                                        # argparse
    ["plan", "--start", "0,0,0", "--goal", "1,0,0", "--T", "2", "--xi", "-0.1,-0.1"],   # the planner's ValueError
])
def test_bad_input_in_a_fresh_process(args):
    r = run(*args)
    assert r.returncode == 2 and r.stdout == ""
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_plan_csv_export(tmp_path):
    import numpy as np

    from passive_last_joint import paper

    out = tmp_path / "plan.csv"
    r = run("plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1",
            "--csv", str(out), "--rate", "20", "--arm", "1.5,1.5,1", "--masses", "10,5,1")
    assert r.returncode == 0, r.stderr
    header = out.read_text().splitlines()[0].split(",")
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert header[:4] == ["t", "x", "y", "theta"] and header[-2:] == ["tau1", "tau2"]
    assert data.shape == (201, 18) and data[-1, 0] == 10.0
    # the file holds what the library computes: the plan and the paper's torque route
    plan, arm = paper.case_plan(paper.ZERO_GRAVITY), paper.case_arm(paper.ZERO_GRAVITY)
    s = plan.sample(data[:, 0])
    np.testing.assert_allclose(data[:, 3], s.theta, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(data[:, -2:], arm.nominal_torques(plan, data[:, 0]), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("extra", [
    ["--csv", "x.csv"],                                     # --rate missing
    ["--csv", "/nonexistent/dir/x.csv", "--rate", "10"],    # cannot write
    ["--csv", "x.csv", "--rate", "0"],
    ["--csv", "x.csv", "--rate", "10", "--arm", "1.5,1.5"],
    ["--csv", "x.csv", "--rate", "10", "--arm", "1.5,1.5,2"],   # K of the arm != --K
])
def test_plan_csv_bad_arguments(extra, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_main("plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1", *extra)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


# ----------------------------------------------------------------- options first, short echoes, whole files

PLAN = ["plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1"]


def _one_line(r, status=2):
    assert r.returncode == status, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    return r.stderr.strip()


@pytest.mark.parametrize("extra, says", [
    (["--arm", "1.5,1.5,1"], "--arm goes with --csv"),
    (["--arm", "1.5,1.5,1", "--masses", "10,5,1"], "--arm goes with --csv"),
    (["--csv", "x.csv", "--rate", "10", "--masses", "10,5,1"], "--masses goes with --arm"),
    (["--rate", "10"], "go together"),
    (["--csv", "x.csv", "--rate", "1e7"], "more than 10^7 rows"),
    (["--csv", "no/such/folder/x.csv", "--rate", "10"], "folder does not exist"),
    (["--csv", ".", "--rate", "10"], "it is a folder"),
    (["--csv", "x.csv", "--rate", "10", "--arm", "1.5,1.5,1", "--masses", "10,5"], "--masses must be 3"),
])
def test_every_option_is_checked_before_anything_is_printed(extra, says, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_main(*PLAN, *extra)
    assert says in _one_line(r)
    assert r.stdout == ""
    assert list(tmp_path.iterdir()) == []


def test_arm_torques_that_cannot_be_written_leave_no_file_and_print_nothing(tmp_path):
    out = tmp_path / "plan.csv"
    r = run("plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1", "--K", "6.666666666666667e-41",
            "--csv", str(out), "--rate", "1", "--arm", "1e-40,1e-40,1e-40", "--masses", "1e40,1e40,1e40")
    _one_line(r)
    assert r.stdout == "" and not out.exists()


@pytest.mark.parametrize("where", ["--T", "--start", "--xi", "--rate", "--csv-folder", "unknown"])
def test_huge_values_are_echoed_as_a_short_prefix(where, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    huge = "7" * 100_000 + "x"
    args = {"--T": [*PLAN[:5], "--T", huge, "--xi", "-0.1,-0.1"],
            "--start": ["plan", "--start", huge, *PLAN[3:]],
            "--xi": [*PLAN[:7], "--xi", huge],
            "--rate": [*PLAN, "--csv", "x.csv", "--rate", huge],
            "--csv-folder": [*PLAN, "--csv", "d" * 100_000 + "/x.csv", "--rate", "10"],
            "unknown": [*PLAN, huge]}[where]
    line = _one_line(run_main(*args))
    assert len(line) < 400, len(line)
    assert "7777777" in line or "ddddddd" in line          # a prefix of the value is still shown


def test_a_failed_rewrite_keeps_the_previous_file(tmp_path):
    """A file-size limit (RLIMIT_FSIZE) cuts the rewrite: the old CSV stays whole, no temporary file is left."""
    import resource

    out = tmp_path / "plan.csv"
    args = (*PLAN, "--csv", str(out), "--rate", "200", "--arm", "1.5,1.5,1")
    assert run(*args).returncode == 0
    before = out.read_bytes()
    assert len(before) > 500_000

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))

    r = subprocess.run([sys.executable, "-m", "passive_last_joint", *args[:-2], "--rate", "201", "--arm", "1.5,1.5,1"],
                       capture_output=True, text=True, preexec_fn=limit)
    assert "cannot write --csv" in _one_line(r) and r.stdout == ""
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["plan.csv"]


def test_ctrl_c_during_the_export_exits_130_with_one_line_and_no_partial_file(tmp_path):
    import signal
    import time

    out = tmp_path / "plan.csv"
    # As from a terminal: SIGINT at its default in the child. A run started in the background
    # (nohup, `cmd &`) inherits SIGINT ignored, and Python then installs no KeyboardInterrupt.
    proc = subprocess.Popen([sys.executable, "-m", "passive_last_joint", *PLAN, "--csv", str(out), "--rate", "50000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 240
    while not any(p.name.endswith(".tmp") for p in tmp_path.iterdir()):      # the export has begun
        assert proc.poll() is None and time.monotonic() < deadline, "the export ended before it could be interrupted"
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, (stdout, stderr, sorted(p.name for p in tmp_path.iterdir()))
    assert stderr.strip() == "interrupted" and stdout == ""
    assert list(tmp_path.iterdir()) == []
