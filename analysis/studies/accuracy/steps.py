"""The pipeline steps of the accuracy study, each a function of JSON-able documents (no file I/O).

``run_ladder_step`` (one scene x method: its ladder), ``run_best_step`` (per scene: the reference
choice, the best answer, the window ladder) and ``run_scene_all`` (all of one scene in this
process, for tests and benchmarks).  The workflow's scripts (workflow/scripts/accuracy_*.py) call
these and write the documents.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Mapping, Sequence

from analysis.errors import AnalysisError
from analysis.studies.accuracy.config import AccuracyConfig
from analysis.studies.accuracy.convergence import choose_reference
from analysis.studies.accuracy.measure import measure, measure_ladder
from analysis.studies.accuracy.settings import REFERENCE_LADDERS, Setting, best_setting, ladder, window_ladder


def read_json(path) -> dict:
    """A JSON document written by a step (NaN allowed)."""
    return json.loads(Path(path).read_text())


def run_ladder_step(cfg: AccuracyConfig, scene_name: str, method: str, log=None) -> dict:
    """The measurements of one (scene, method) ladder, as a JSON-able document."""
    base = cfg.scenes[scene_name]
    settings = ladder(cfg, scene_name, method)
    rows = measure_ladder(base, settings, max_cpu_seconds=cfg.spec["max_cpu_seconds"], log=log)
    return {"scene": scene_name, "method": method, "mode": cfg.mode, "scene_dict": base.to_dict(),
            "measurements": rows}


def run_best_step(cfg: AccuracyConfig, scene_name: str, ladder_docs: Mapping[str, Mapping], log=None) -> dict:
    """Choose the reference from the reference ladders, run the best answer and the window ladder."""
    base = cfg.scenes[scene_name]
    ladders = {m: doc["measurements"] for m, doc in ladder_docs.items()}
    ref = choose_reference(ladders, cfg.reference_order, cfg.criteria)
    ref_setting = Setting.from_dict(ref["setting"])
    b = best_setting(cfg, ref_setting)
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    log(f"{scene_name}: reference {ref['method']} {ref_setting.label}: {ref['reason']}")
    best = measure(base, b, log=log)
    if best["status"] == "failed":
        raise AnalysisError(f"{scene_name}: the best run ({b.label}) failed: {best['error_message']}")
    windows = measure_ladder(base, window_ladder(cfg, ref_setting), log=log, stop_after_failure=False)
    return {"scene": scene_name, "mode": cfg.mode, "reference": ref, "best": best, "windows": windows}


def run_scene_all(cfg: AccuracyConfig, scene_name: str, methods: Sequence[str] | None = None, log=None):
    """Every ladder, the best answer and the window ladder of one scene, in this process."""
    methods = list(methods or cfg.methods())
    docs = {m: run_ladder_step(cfg, scene_name, m, log=log) for m in methods}
    ref_docs = {m: docs[m] for m in REFERENCE_LADDERS if m in docs}
    best = run_best_step(cfg, scene_name, ref_docs, log=log)
    return docs, best

