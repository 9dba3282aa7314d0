"""The benchmark script starts (it is never run, let alone timed, in the tests)."""

import subprocess
import sys
from pathlib import Path

RUN = Path(__file__).resolve().parents[1] / "benchmarks" / "run.py"


def test_benchmark_help():
    done = subprocess.run([sys.executable, str(RUN), "--help"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "--quick" in done.stdout and "--max-n" in done.stdout
