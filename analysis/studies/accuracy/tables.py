"""The CSV rows of a scene (errors and costs of every rung), the cheapest rung per method, the README table.

Stage 4 of the accuracy study.  Pandas DataFrames in and out; no file I/O.
"""

from __future__ import annotations

from typing import Mapping, Sequence

from analysis.studies.accuracy.convergence import compare
from analysis.studies.accuracy.settings import METHODS
from analysis.studies.accuracy.text import clip, dash, fmt, markdown_table, pct

CSV_COLUMNS = [
    "scene", "dense", "method", "setting", "value", "value2", "is_reference", "is_best", "status",
    "error_message", "seeds", "transient", "window", "beta", "beta_se", "beta_se_block",
    "beta_best", "beta_se_best", "beta_diff", "beta_floor", "beta_rel_err", "beta_rel_floor",
    "beta_resolved", "beta_tol_abs", "sigma_rms", "sigma_floor", "criterion", "primary_error", "primary_floor",
    "reach_beta", "reach_sigma", "reach", "cpu_seconds", "cpu_per_period", "events", "steps",
    "events_per_period", "periods", "regime", "regimes", "tc_elastic_fraction", "sticks_per_period",
    "pair_contact_fraction", "max_overlap",
]


def flat_row(scene_name: str, dense: bool, m: Mapping, best: Mapping, criteria: Mapping,
             *, is_reference: bool = False, is_best: bool = False) -> dict:
    """One CSV row: a measurement, its errors against the best, its cost."""
    s = m["setting"]
    c = compare(m, best, criteria) if best is not None else {}
    row = {k: None for k in CSV_COLUMNS}
    row.update(
        scene=scene_name, dense=bool(dense), method=s["method"], setting=s["label"], value=s.get("value"),
        value2=s.get("value2"), is_reference=bool(is_reference), is_best=bool(is_best),
        status=m.get("status"), error_message=m.get("error_message"),
        seeds=len(m.get("seeds_done") or []), transient=s["transient"], window=s["window"],
        beta=m.get("beta"), beta_se=m.get("beta_se"), beta_se_block=m.get("beta_se_block"),
        cpu_seconds=m.get("cpu_seconds"), cpu_per_period=m.get("cpu_per_period"), events=m.get("events"),
        steps=m.get("steps"), events_per_period=m.get("events_per_period") or m.get("failed_events_per_period"),
        periods=m.get("periods"), regime=m.get("regime"),
        regimes=";".join(m.get("regimes") or []) or None,
        tc_elastic_fraction=m.get("tc_elastic_fraction"), sticks_per_period=m.get("sticks_per_period"),
        pair_contact_fraction=m.get("pair_contact_fraction"), max_overlap=m.get("max_overlap"),
    )
    for k in ("beta_best", "beta_se_best", "beta_diff", "beta_floor", "beta_rel_err", "beta_rel_floor",
              "beta_resolved", "beta_tol_abs", "sigma_rms", "sigma_floor", "criterion", "primary_error", "primary_floor",
              "reach_beta", "reach_sigma", "reach"):
        if k in c:
            row[k] = c[k]
    return row


def profile_rows(scene_name: str, m: Mapping, is_best: bool = False) -> list[dict]:
    """One row per bead of a measurement's profile (zbar, sigma and their errors)."""
    s = m["setting"]
    if m.get("sigma") is None:
        return []
    out = []
    for i, (zb, sg) in enumerate(zip(m["zbar"], m["sigma"])):
        out.append({"scene": scene_name, "method": s["method"], "setting": s["label"], "is_best": is_best,
                    "bead": i + 1, "zbar": zb, "sigma": sg,
                    "zbar_se": (m.get("zbar_se") or [None] * len(m["zbar"]))[i],
                    "sigma_se": (m.get("sigma_se") or [None] * len(m["sigma"]))[i]})
    return out


def scene_table(scene_name: str, dense: bool, ladders: Mapping[str, Sequence[Mapping]], best_doc: Mapping,
                criteria: Mapping) -> tuple[list[dict], list[dict]]:
    """CSV rows and profile rows of one scene from its ladder measurements and its best document."""
    best = best_doc["best"]
    ref = best_doc["reference"]
    rows, prof = [], []
    ref_label = ref["setting"]["label"]
    for m in METHODS:
        for meas in ladders.get(m, []):
            is_ref = (m == ref["method"] and meas["setting"]["label"] == ref_label)
            rows.append(flat_row(scene_name, dense, meas, best, criteria, is_reference=is_ref))
            prof += profile_rows(scene_name, meas)
    for meas in best_doc.get("windows", []):
        rows.append(flat_row(scene_name, dense, meas, best, criteria))
        prof += profile_rows(scene_name, meas)
    rows.append(flat_row(scene_name, dense, best, best, criteria, is_reference=True, is_best=True))
    prof += profile_rows(scene_name, best, is_best=True)
    return rows, prof


def build_tables(cfg, ladder_docs: Mapping[str, Mapping[str, Mapping]],
                 best_docs: Mapping[str, Mapping]):
    """(rows DataFrame with CSV_COLUMNS, profiles DataFrame) over all scenes of ``cfg`` (an AccuracyConfig)."""
    import pandas as pd

    rows, prof = [], []
    for name in cfg.scene_names:
        ladders = {m: doc["measurements"] for m, doc in ladder_docs.get(name, {}).items()}
        r, p = scene_table(name, cfg.dense.get(name, False), ladders, best_docs[name], cfg.criteria)
        rows += r
        prof += p
    return pd.DataFrame(rows, columns=CSV_COLUMNS), pd.DataFrame(prof)


def cheapest(df):
    """Per (scene, method): the cheapest row that reaches the best answer (pandas DataFrame in/out)."""
    import pandas as pd

    out = []
    for (scene, method), g in df[~df["is_best"].astype(bool)].groupby(["scene", "method"], sort=False):
        ok = g[g["reach"] == True]  # noqa: E712 (None/NaN are not True)
        ran = g[g["status"].isin(["ok", "partial"])]
        if len(ok):
            r = ok.sort_values("cpu_seconds").iloc[0]
            out.append({"scene": scene, "method": method, "setting": r["setting"], "reached": True,
                        "cpu_seconds": r["cpu_seconds"], "cpu_per_period": r["cpu_per_period"],
                        "error": r["primary_error"], "floor": r["primary_floor"], "criterion": r["criterion"],
                        "note": ""})
        else:
            if len(ran):
                r = ran.sort_values("primary_error", na_position="last").iloc[0]
                note = (f"none reaches; closest {r['setting']} ({pct(r['primary_error'])}, "
                        f"{fmt(r['cpu_seconds'], '.3g')} s)")
            else:
                note = "none ran: " + "; ".join(sorted(set(clip(x, 80) for x in g["error_message"].dropna())))
            out.append({"scene": scene, "method": method, "setting": None, "reached": False,
                        "cpu_seconds": None, "cpu_per_period": None, "error": None, "floor": None,
                        "criterion": g["criterion"].dropna().iloc[0] if g["criterion"].notna().any() else None,
                        "note": note})
    return pd.DataFrame(out)


def readme_table(df) -> str:
    """The README table: per scene and method, the cheapest setting reaching the best answer, and its cost.

    ``x ref/T`` is that setting's CPU per simulated period over the reference rung's (the ladders
    of different methods may use different windows and seeds; per period they compare directly).
    """
    ch = cheapest(df)
    ref_cost = {}
    for scene, g in df[df["is_reference"].astype(bool) & ~df["is_best"].astype(bool)].groupby("scene"):
        ref_cost[scene] = g["cpu_per_period"].iloc[0]
    rows = []
    for r in ch.itertuples():
        if r.method == "window":
            continue
        ratio = "-"
        if r.reached and ref_cost.get(r.scene):
            ratio = fmt(r.cpu_per_period / ref_cost[r.scene], ".3g")
        rows.append([r.scene, r.method, dash(r.setting), fmt(r.cpu_seconds, ".3g") if r.reached else "-",
                     fmt(r.cpu_per_period, ".2g") if r.reached else "-", ratio,
                     pct(r.error) if r.reached else "-", pct(r.floor) if r.reached else "-",
                     dash(r.criterion), clip(r.note, 200)])
    return markdown_table(["scene", "method", "cheapest setting reaching the best answer", "CPU s",
                           "CPU s/T", "x ref/T", "error", "stat. floor", "criterion", "note"], rows)


