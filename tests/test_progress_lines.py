"""analysis.progress: the line a long loop prints (items done, total, estimated end), with a
fake clock so that every number is exact; and that a workflow job's progress reaches the stderr
its log replaced (analysis.campaign.execute.terminal_stream)."""
from __future__ import annotations

import io
import os
from datetime import datetime, timezone

from analysis.campaign.execute import redirect_output, terminal_stream
from analysis.progress import Progress, clock_text


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_lines_rate_and_estimated_end():
    clock, out = Clock(), io.StringIO()
    noon = datetime(2026, 12, 25, 12, 0, 0, tzinfo=timezone.utc)
    p = Progress(10, "paper_readings batch", unit="runs", stream=out, every=30, clock=clock, now=lambda: noon)
    clock.t = 160.0  # 2 runs in 60 s: 8 left at 30 s each, 240 s
    assert p.update(2) == "paper_readings batch: 2/10 runs done, estimated end 12:04:00 UTC (in 4 min)"
    clock.t = 170.0
    assert p.update(3) is None  # 10 s after the last line: nothing
    clock.t = 200.0  # 5 runs in 100 s: 5 left, 100 s
    assert p.update(5) == "paper_readings batch: 5/10 runs done, estimated end 12:01:40 UTC (in 2 min)"
    clock.t = 201.0
    assert p.update(10) == "paper_readings batch: 10/10 runs done in 2 min"  # the last line always
    assert out.getvalue().count("\n") == 3
    assert Progress(4, "x", stream=out, clock=clock).update(0) == "x: 0/4 items done, estimated end not known yet"


def test_clock_text():
    assert [clock_text(s) for s in (45, 89.4, 360, 5399, 9000)] == ["45 s", "89 s", "6 min", "90 min", "2.5 h"]


def test_a_job_writes_progress_to_the_stderr_its_log_replaced(tmp_path):
    r, w = os.pipe()
    saved = os.dup(2)
    os.dup2(w, 2)  # the "terminal": a pipe we read back
    try:
        assert terminal_stream() is None
        with redirect_output(tmp_path / "job.log"):
            os.write(2, b"into the log\n")
            Progress(1, "job", stream=terminal_stream()).update(1)
        assert terminal_stream() is None
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(w)
    seen = os.read(r, 1000).decode()
    os.close(r)
    assert seen.startswith("job: 1/1 items done in ") and "into the log" not in seen
    assert "into the log" in (tmp_path / "job.log").read_text()


def test_the_study_loops_that_print_progress_import_it():
    """The readings batches and the second quasi-2D study's re-read import analysis.progress lazily,
    inside the loop's function; a module move once left them pointing at analysis.studies.progress.
    Both functions run here on no work (no solver)."""
    import io
    from contextlib import redirect_stderr

    from analysis.studies.dispersion2 import rules as v2
    from analysis.studies.readings import plan as PR

    rows, profiles, curves = PR.run_tasks([], None)
    assert len(rows) == len(profiles) == len(curves) == 0
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d, redirect_stderr(io.StringIO()):
        (Path(d) / "re.json").write_text("[]")
        assert v2.load_cells(d, Path(d) / "re.json", d) == []
