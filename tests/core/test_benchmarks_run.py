"""The cheaper benchmarks of the README's list run to the end on tiny inputs.

They call the library's own APIs, which move under them: two of them had stopped running
(``bench_kernels.py`` on kernels registered by other modules, ``bench_reproduce.py`` on the
runner's report) without any test noticing. Each runs in a fresh process, as a user runs it;
what is asserted is that it finishes and prints its result line, not any timing.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"

CASES = {
    "bench_reproduce.py": (["--runs", "1"], "speed-up 1 -> 2 jobs:"),
    "bench_kernels.py": (["--blocks", "1", "--seeds", "1"], "identical in both modes: True"),
    "episode_anatomy.py": (["--seeds", "1"], "planning queries by answer"),
    "conflict_vs_stops.py": (["--seeds", "1"], "precision"),
    "human_elbow.py": (["--seeds", "1", "--layouts", "fig2"], "human elbow behind the base"),
    "bench_perception.py": (["--frames", "4"], "cell accuracy"),
    "bench_lookahead.py": (["--seeds", "1"], "median_expansions"),
}


@pytest.mark.parametrize("script", CASES, ids=list(CASES))
def test_the_benchmark_runs_to_its_result(script, tmp_path):
    if script == "bench_kernels.py":
        pytest.importorskip("numba")
        if os.environ.get("SHAREDTABLE_JIT") == "0":
            pytest.skip("SHAREDTABLE_JIT=0 keeps the kernels interpreted")
    args, says = CASES[script]
    out = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), *args],
        capture_output=True, text=True, cwd=tmp_path, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert says in out.stdout, out.stdout[-2000:]
