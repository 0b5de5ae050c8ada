"""The summary of the accuracy study: the README table and one headline per scene.

Stage 6 of the accuracy study (markdown only; the rules write it).
"""

from __future__ import annotations

from typing import Mapping

from analysis.scene import canon
from analysis.studies.accuracy.tables import readme_table
from analysis.studies.accuracy.text import fmt, pct
from analysis.studies.accuracy.verdict import ran


def summary_markdown(cfg, df, verdict_heads: Mapping[str, str]) -> str:
    """The summary: the README table and one line per scene on the reference and the verdicts.

    ``cfg``: the AccuracyConfig; ``verdict_heads``: scene name -> :func:`verdict_headline`.
    """
    lines = [f"# Accuracy and cost (mode `{cfg.mode}`)", ""]
    lines.append(f"Criterion: beta within {pct(cfg.criteria['rel_tol'])} of the best converged answer or within "
                 f"{canon(cfg.criteria['n_sigma'])} combined standard errors (sigma profile when beta_best = 0). "
                 "CPU seconds are process CPU time of the whole ensemble (transient included), measured in one "
                 "run on one machine; CPU s/T per simulated period; 'x ref/T' is the cost per period over the "
                 "scene's reference setting's.")
    lines.append("")
    lines.append(readme_table(df))
    lines.append("")
    for name, head in verdict_heads.items():
        lines.append(f"- **{name}**: {head}")
    lines.append("")
    return "\n".join(lines)


def verdict_headline(scene_name: str, df, best_doc: Mapping) -> str:
    """One line on a scene: its reference and best answer, and whether each method reaches it."""
    d = df[df["scene"] == scene_name]
    ref = best_doc["reference"]
    b = best_doc["best"]
    parts = [f"reference {ref['method']} {ref['setting']['label']} "
             f"({'converged' if ref['converged'] else 'not converged'}), beta = {fmt(b.get('beta'))} ± "
             f"{fmt(b.get('beta_se'), '.2g')}, regime {b.get('regime')}"]
    tcr, clr = ran(d, "tc"), ran(d, "cluster")
    if len(tcr) and len(clr):
        same = (tcr.iloc[0]["reach"] == True) and (clr.iloc[0]["reach"] == True)  # noqa: E712
        conv = {m: bool((ref.get("ladders", {}).get(m) or {}).get("converged")) for m in ("tc", "cluster")}
        unconv = [name for name, m in (("TC", "tc"), ("cluster", "cluster")) if not conv[m]]
        parts.append(("TC and cluster give one answer" if same else
                      f"TC ({tcr.iloc[0]['setting']}: beta {fmt(tcr.iloc[0]['beta'])}) and cluster disagree")
                     + (f" ({' and '.join(unconv)} not converged)" if unconv else ""))
    st = ran(d, "stepped")
    if len(st):
        parts.append(f"stepped {st.iloc[0]['setting']}: "
                     f"{'reaches it' if st.iloc[0]['reach'] == True else 'does not reach it'} "  # noqa: E712
                     f"({pct(st.iloc[0]['primary_error'])})")
    for m in ("lammps_hooke", "lammps_hertz"):
        g = d[(d["method"] == m) & d["status"].isin(["ok", "partial"])].sort_values(["value", "value2"])
        if len(g):
            r = g.iloc[-1]
            parts.append(f"{m.split('_')[1]} {r['setting']}: "
                         f"{'reaches it' if r['reach'] == True else 'does not reach it'} "  # noqa: E712
                         f"({pct(r['primary_error'])})")
    return "; ".join(parts) + "."


