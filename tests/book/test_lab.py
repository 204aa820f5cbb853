"""``make lab`` starts JupyterLab on book/ and opens a chapter as a notebook.

The test runs ``make lab`` itself (which installs JupyterLab from requirements-lab.txt the
first time, as on a fresh clone) on a free port with a token of its own, asks the server's
REST API for a chapter as a notebook (jupytext's contents manager reads the MyST ``.md``),
then shuts the server down through the API.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import time
import urllib.error
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHAPTER = "03_planning.md"
START_TIMEOUT = 600.0   # the first run installs JupyterLab


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url, token, method="GET"):
    req = urllib.request.Request(url, method=method, headers={"Authorization": f"token {token}"})
    with urllib.request.urlopen(req, timeout=30) as r:
        body = r.read()
    return json.loads(body) if body else None


def test_make_lab_serves_a_chapter_as_a_notebook(tmp_path):
    port, token = _free_port(), secrets.token_hex(16)
    args = (f"--no-browser --ip=127.0.0.1 --port={port} --ServerApp.port_retries=0 "
            f"--IdentityProvider.token={token} --ServerApp.root_dir={ROOT / 'book'}")
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE") and k != "MFLAGS"}
    env["JUPYTER_RUNTIME_DIR"] = str(tmp_path / "runtime")
    log = tmp_path / "lab.log"
    with log.open("w") as out:
        proc = subprocess.Popen(["make", "--no-print-directory", "lab", f"LAB_ARGS={args}"], cwd=ROOT, env=env,
                                stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while True:
            assert proc.poll() is None, f"make lab exited with {proc.returncode}:\n{log.read_text()[-3000:]}"
            try:
                _get(f"{base}/api/status", token)
                break
            except (urllib.error.URLError, ConnectionError, OSError):
                assert time.monotonic() < deadline, f"JupyterLab did not start:\n{log.read_text()[-3000:]}"
                time.sleep(1.0)
        model = _get(f"{base}/api/contents/{CHAPTER}?type=notebook&content=1", token)
        assert model["type"] == "notebook", model["type"]
        cells = model["content"]["cells"]
        assert any(c["cell_type"] == "code" and "passive_last_joint" in "".join(c["source"]) for c in cells)
        lab = urllib.request.urlopen(urllib.request.Request(f"{base}/lab", headers={
            "Authorization": f"token {token}"}), timeout=30)
        assert lab.status == 200
        _get(f"{base}/api/shutdown", token, method="POST")
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:           # only the process group this test started
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=30)
