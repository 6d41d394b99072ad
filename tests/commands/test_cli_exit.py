"""The program ends as soon as its command is done (``fmireach.cli.end_process``), and loses nothing on the way out."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
AIRPLANE = ROOT / "examples" / "airplane" / "problem.toml"


def _program(body: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """Return the finished run of a Python program that ends through ``fmireach.cli.main()``."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}  # C's stdout then buffers in a pipe
    return subprocess.run([sys.executable, "-c", textwrap.dedent(body)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=120)


def test_atexit_handlers_threads_and_c_buffers_run_before_the_end(tmp_path):
    done = _program("""
        import atexit, ctypes, sys, threading, time
        import fmireach.cli
        atexit.register(lambda: open("atexit.txt", "w").write("ran"))
        def late():
            time.sleep(1.0)
            open("thread.txt", "w").write("joined")
        threading.Thread(target=late).start()
        ctypes.CDLL(None).printf(b"from C, unflushed")
        sys.argv = ["fmireach", "compare", "absent-old.json", "absent-new.json"]
        fmireach.cli.main()
        raise AssertionError("main() returned")
    """, tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("fmireach: ") and "absent-old.json" in done.stderr
    assert (tmp_path / "atexit.txt").read_text() == "ran"
    assert (tmp_path / "thread.txt").read_text() == "joined"
    assert done.stdout == "from C, unflushed"


def test_a_verify_run_writes_its_files_and_its_whole_output(tmp_path):
    report, summary = tmp_path / "r.json", tmp_path / "s.json"
    done = subprocess.run([sys.executable, "-m", "fmireach.cli", "verify", str(AIRPLANE), "--jobs", "1",
                           "--report", str(report), "--summary", str(summary)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0].endswith("s)") and "violated" in done.stdout.splitlines()[0]
    assert done.stdout.endswith("exit code 0\n")
    assert json.loads(report.read_text())["verdict"] == "violated"
    assert json.loads(summary.read_text())["problems"][0]["outcome"] == "expected"


def test_main_with_arguments_returns_its_exit_code():
    from fmireach.cli import main

    assert main(["compare", "absent-old.json", "absent-new.json"]) == 2
