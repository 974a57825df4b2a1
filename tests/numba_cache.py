"""Shared by the tests that numba's disk cache serves compiled kernels to a new process."""

import subprocess
import sys


def second_process_cache_counts(probe: str) -> tuple[int, int, list[list[str]]]:
    """Run ``probe`` (Python printing ``hits misses``) in two fresh processes, one after the
    other; return the second's ``(hits, misses)`` and both outputs (for the failure text)."""
    runs = [
        subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       check=True).stdout.split()
        for _ in range(2)
    ]  # fmt: skip
    hits, misses = map(int, runs[1])
    return hits, misses, runs
