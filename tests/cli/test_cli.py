"""The command line: results on good input; one line on stderr and status 2 on bad input."""

import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "passive_last_joint", *args], capture_output=True, text=True)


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
    r = run(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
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
    r = run("plan", "--start", "0.5,1,0", "--goal", "1.5,2,45", "--T", "10", "--xi", "-0.1,-0.1", *extra)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
