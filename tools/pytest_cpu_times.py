"""A pytest plugin: each test's CPU seconds (this process and its reaped children: Snakemake,
LAMMPS, solver subprocesses) and wall seconds, setup to teardown, appended as JSON lines to
``$SUITE_CPU_OUT-<worker>.jsonl`` (nothing without that variable).  On a shared machine the wall
times grow with the load and the CPU times much less, so the CPU sum is what compares two runs
(tools/test_durations.py makes the table of docs/testing.md from these files).

    SUITE_CPU_OUT=/tmp/t PYTHONPATH=$PWD .venv/bin/python -m pytest -p tools.pytest_cpu_times -n 2 --dist loadgroup
"""
import json
import os
import resource
import time

import pytest


def _cpu() -> float:
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    c0, t0 = _cpu(), time.perf_counter()
    yield
    out = os.environ.get("SUITE_CPU_OUT")
    if out:
        with open(f"{out}-{os.environ.get('PYTEST_XDIST_WORKER', 'main')}.jsonl", "a", encoding="utf-8") as f:
            f.write(json.dumps({"id": item.nodeid, "cpu": _cpu() - c0, "wall": time.perf_counter() - t0}) + "\n")
