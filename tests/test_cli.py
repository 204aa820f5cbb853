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
