"""The verdict of one scene (markdown), written from the measurements only.

Stage 5 of the accuracy study: the CSV rows and the profiles of a scene, its best document and the
column-drop evidence -> four sections (best answer; do the reference regularizations converge;
does LAMMPS converge as kn -> infinity; why; the reference here).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from analysis.scene import Scene, canon
from analysis.studies.accuracy.convergence import agrees
from analysis.studies.accuracy.settings import sci
from analysis.studies.accuracy.text import clip, dash, fmt, markdown_table, pct


def _rows_of(df, method):
    """The rows of a method, coarse to fine (t_c, v_stick, dt falling; kn, dt_fraction rising)."""
    g = df[(df["method"] == method) & ~df["is_best"].astype(bool)]
    if method in ("tc", "cluster", "stepped"):
        return g.sort_values("value", ascending=False)
    if method.startswith("lammps"):
        return g.sort_values(["value", "value2"])
    return g.sort_values("window")


def ran(df, method):
    """Rows of a method that produced an answer (the best row excluded), finest first."""
    g = _rows_of(df, method)
    g = g[g["status"].isin(["ok", "partial"])]
    return g.iloc[::-1]


def _ladder_md(df, method, param_name):
    """The markdown table of a ladder's rungs, coarse to fine (missing values: '-' or an empty note)."""
    g = _rows_of(df, method)
    if not len(g):
        return "(not measured)\n"
    rows = []
    for r in g.itertuples():
        rows.append([r.setting, r.status, fmt(r.beta), fmt(r.beta_se, ".2g"),
                     pct(r.beta_rel_err) if r.beta_resolved else fmt(r.beta_diff, ".2g"),
                     pct(r.sigma_rms), pct(r.sigma_floor), "yes" if r.reach is True else "no",
                     fmt(r.events_per_period, ".3g"), fmt(r.cpu_seconds, ".3g"), dash(r.regime),
                     clip(r.error_message, 90)])
    return markdown_table([param_name, "status", "beta", "+-", "beta error", "sigma rms err", "floor",
                           "reaches", "events/T", "CPU s", "regime", "note"], rows) + "\n"


def lammps_convergence(df, method: str, criteria: Mapping, profiles=None) -> dict:
    """Does a LAMMPS ladder converge in kn (at the dt_fraction with the most kn values)?"""
    g = df[(df["method"] == method) & df["status"].isin(["ok", "partial"])]
    if not len(g):
        return {"measured": False}
    dfs = g.groupby("value2")["value"].nunique().sort_values(ascending=False)
    df0 = dfs.index[0]
    h = g[g["value2"] == df0].sort_values("value")
    out = {"measured": True, "dt_fraction": df0, "kn": h["value"].tolist(),
           "reach": h["reach"].tolist(), "error": h["primary_error"].tolist()}
    if len(h) >= 2 and profiles is not None:
        a, b = h.iloc[-2], h.iloc[-1]
        pa = profiles[(profiles["method"] == method) & (profiles["setting"] == a["setting"])]
        pb = profiles[(profiles["method"] == method) & (profiles["setting"] == b["setting"])]
        ma = {"status": "ok", "beta": a["beta"], "beta_se": a["beta_se"], "sigma": pa["sigma"].tolist(),
              "sigma_se": pa["sigma_se"].tolist()}
        mb = {"status": "ok", "beta": b["beta"], "beta_se": b["beta_se"], "sigma": pb["sigma"].tolist(),
              "sigma_se": pb["sigma_se"].tolist()}
        ok, c = agrees(mb, ma, criteria)
        out.update(self_converged=ok, last=(a["setting"], b["setting"]), compare=c)
    return out


def regularization_answer(conv_tc: bool, conv_cluster: bool, reach_tc: bool, reach_cluster: bool) -> str:
    """The answer to "do the reference solver's regularizations converge to one answer?".

    ``conv_*``: the ladder's two finest rungs that ran agree (:func:`ladder_convergence`);
    ``reach_*``: its finest rung reaches the best answer (the reference ladder re-run long).
    "No" only when both ladders converge, to different answers; when one ladder converges and the
    other has not (at its finest affordable rung), the answer says which one converges.
    """
    if conv_tc and conv_cluster:
        if reach_tc and reach_cluster:
            return "**Yes**: both ladders converge, to one answer"
        return "**No**: both ladders converge, to different answers"
    if conv_tc or conv_cluster:
        good, other = ("cluster", "TC") if conv_cluster else ("TC", "cluster")
        if reach_tc and reach_cluster:
            return (f"**Not shown**: the {good} ladder converges; the {other} ladder has not converged, "
                    f"though its finest rung agrees with the best answer")
        return (f"**Only the {good} ladder converges**: the {other} ladder has not converged at its finest "
                f"affordable rung, and that rung does not reach the {good} answer")
    if reach_tc and reach_cluster:
        return "**Not shown**: neither ladder has converged, though their finest rungs agree"
    return "**Not shown**: neither ladder has converged at its finest affordable rung, and they disagree"


def _is_true(x) -> bool:
    return x is True or x == True  # noqa: E712 (numpy bools; None / NaN are not True)


def _intro(scene_name: str, scene: Scene, description: str, dense: bool) -> list[str]:
    return [f"# Accuracy verdict: `{scene_name}`", "",
            f"{description}.  N = {scene.N}, omega = {canon(scene.omega)}, a = {canon(scene.a)} "
            f"(Gamma = {scene.Gamma:.3g}), e = {canon(scene.e)}, e' = {canon(scene.e_wall)}, plate law "
            f"{scene.plate_law}, {scene.samples_per_period} samples per period, random initial gaps.  "
            f"{'Dense scene.' if dense else ''}", ""]


def _best_section(ref: Mapping, best: Mapping, criteria: Mapping) -> list[str]:
    bs = best["setting"]
    lines = ["## Best converged answer", ""]
    lines.append(f"Reference method: **{ref['method']}** at **{ref['setting']['label']}** "
                 f"({'converged' if ref['converged'] else 'NOT converged'}).  {ref['reason']}.")
    lines.append("")
    lines.append(f"Best answer ({bs['label']}): beta = {fmt(best.get('beta'))} ± {fmt(best.get('beta_se'), '.2g')} "
                 f"(jackknife over {len(best.get('seeds_done') or [])} runs), regime {best.get('regime')}, "
                 f"CPU {fmt(best.get('cpu_seconds'), '.3g')} s.  sigma_i = "
                 + ", ".join(fmt(x, ".4g") for x in (best.get("sigma") or [])) + ".")
    lines.append("")
    lines.append(f"A row *reaches* the best answer if beta is within {pct(criteria['rel_tol'])} or "
                 f"{canon(criteria['n_sigma'])} combined standard errors; when beta_best = 0 (a rigid or resting "
                 f"column) the sigma profile must be within {pct(criteria['rel_tol'])} RMS (or "
                 f"{canon(criteria['n_sigma'])} floors) and |beta| within rel_tol / H_fit (ln sigma changing by "
                 f"at most {pct(criteria['rel_tol'])} over the fit range of height H_fit) or "
                 f"{canon(criteria['n_sigma'])} errors.")
    lines.append("")
    return lines


def _regularizations_section(d, ref: Mapping) -> tuple[list[str], bool | None]:
    """Question 1 (TC and cluster ladders); also whether their finest rungs give one answer."""
    lines = ["## 1. Do the reference solver's regularizations converge to one answer?", ""]
    conv = {}
    for m, pname in (("tc", "t_c"), ("cluster", "v_stick")):
        c = ref["ladders"].get(m)
        lines.append(f"**{m}** ladder ({pname} -> 0): " + (
            ("converged" if c["converged"] else "not converged") + f" -- {c['reason']}." if c else "not measured."))
        lines.append("")
        lines.append(_ladder_md(d, m, pname))
        conv[m] = bool(c and c["converged"])
    tcr, clr = ran(d, "tc"), ran(d, "cluster")
    if not (len(tcr) and len(clr)):
        lines += ["Answer: not enough rungs ran to say.", ""]
        return lines, None
    tf, cf = tcr.iloc[0], clr.iloc[0]  # smallest t_c, smallest v_stick
    reach_t, reach_c = _is_true(tf["reach"]), _is_true(cf["reach"])
    ans = regularization_answer(conv["tc"], conv["cluster"], reach_t, reach_c)
    lines.append(
        f"Answer: {ans}.  Finest TC rung {tf['setting']}: beta = {fmt(tf['beta'])} ± {fmt(tf['beta_se'], '.2g')}, "
        f"sigma rms {pct(tf['sigma_rms'])} from the best; finest cluster rung {cf['setting']}: beta = "
        f"{fmt(cf['beta'])} ± {fmt(cf['beta_se'], '.2g')}, sigma rms {pct(cf['sigma_rms'])}.")
    failed_tc = d[(d["method"] == "tc") & ~d["status"].isin(["ok", "partial"])]
    if len(failed_tc):
        lines.append("")
        lines.append("TC rungs that could not run: " + "; ".join(
            f"{r.setting}: {r.status}" + (f" (> {fmt(r.events_per_period, '.3g')} events per period)"
                                          if r.events_per_period else "")
            for r in failed_tc.itertuples()) + ".")
    epp = tcr.iloc[::-1][["setting", "events_per_period"]].values.tolist()
    if epp:
        lines.append("")
        lines.append("Cost of the TC model as t_c -> 0 (events per period): " +
                     ", ".join(f"{s}: {fmt(x, '.3g')}" for s, x in epp) + ".  Cluster regularization: " +
                     ", ".join(f"{s}: {fmt(x, '.3g')}" for s, x in
                               clr.iloc[::-1][["setting", "events_per_period"]].values.tolist()) + ".")
    lines.append("")
    return lines, bool(reach_t and reach_c)


def _lammps_section(d, pr, criteria: Mapping) -> tuple[list[str], dict]:
    """Question 2 (LAMMPS as kn -> infinity), and each contact law's :func:`lammps_convergence`."""
    lines = ["## 2. Does LAMMPS converge to it as kn -> infinity?", ""]
    lam_ans = {}
    for m in ("lammps_hooke", "lammps_hertz"):
        lines.append(f"**{m.split('_')[1]}**:")
        lines.append("")
        lines.append(_ladder_md(d, m, "kn, dt_fraction"))
        lc = lammps_convergence(d, m, criteria, pr)
        lam_ans[m] = lc
        if lc.get("measured"):
            reach_last = lc["reach"][-1] is True if lc["reach"] else False
            txt = (f"At dt_fraction {canon(float(lc['dt_fraction']))}, kn = "
                   + ", ".join(sci(k) for k in lc["kn"]) + ": error against the best "
                   + ", ".join(pct(x) for x in lc["error"]) + ".  ")
            if "self_converged" in lc:
                c = lc["compare"]
                txt += (f"The two stiffest ({lc['last'][0]} vs {lc['last'][1]}) "
                        f"{'agree with each other' if lc['self_converged'] else 'still differ'} "
                        f"(beta diff {fmt(c['beta_diff'], '.2g')}, floor {fmt(c['beta_floor'], '.2g')}; "
                        f"sigma rms {pct(c['sigma_rms'])}, floor {pct(c['sigma_floor'])}).  ")
            txt += ("The stiffest reaches the best answer." if reach_last else
                    "The stiffest does **not** reach the best answer.")
            lines.append(txt)
        lines.append("")
    return lines, lam_ans


def _soft_sphere_line(normal: str, soft: Sequence[Mapping], icm: Mapping, clu: Sequence[float]) -> str:
    rs = [ev["restitution"] for ev in soft]
    spread = max(rs) - min(rs)
    hard = ("collapse, column restitution 0" if icm["collapse"]
            else f"column restitution {icm['restitution']:.3f}")
    return (f"- Soft spheres ({normal}): column restitution {min(rs):.3f}..{max(rs):.3f} over kn = "
            f"{sci(soft[0]['value'])}..{sci(soft[-1]['value'])} -- "
            f"{'independent of kn to 0.01' if spread < 0.01 else 'dependent on kn'}; hard spheres: ICM "
            f"{hard}, cluster regularization {', '.join(f'{x:.3f}' for x in clu)}.  "
            + ("The kn -> infinity limit of a soft column impact is not the hard-sphere one: the "
               "detachment effect (all contacts of a soft column are compressed together and share the "
               "impulse, so the column's loss is not that of a sequence of binary collisions, however stiff "
               "the contacts)." if abs(np.mean(rs) - (0.0 if icm["collapse"] else icm["restitution"])) > 0.05
               else "Soft and hard column impacts agree here."))


def _evidence_section(d, evidence: Sequence[Mapping] | None) -> list[str]:
    """Section 3: the column-drop table and what it says; TC's elastic fraction; LAMMPS contacts."""
    lines = ["## 3. Why: the evidence", ""]
    if evidence:
        lines.append("Column-drop experiment: the touching column (gaps 1e-9 d) falls at speed 1 onto a static "
                     "plate without gravity -- one impact through enduring contacts.  Column restitution = "
                     "centre-of-mass speed after / before; hard spheres (ICM, the paper's Eqs. 3-4 in time "
                     "order) collapse inelastically for small e.")
        lines.append("")
        lines.append(markdown_table(["model", "setting", "column restitution", "KE out / in", "v bottom",
                                     "v top", "inelastic collapse"],
                                    [[ev["model"], "-" if ev["value"] is None else sci(ev["value"]),
                                      fmt(ev["restitution"], ".3f"), fmt(ev["energy_ratio"], ".3f"),
                                      fmt(ev["v_bottom"], ".3f"), fmt(ev["v_top"], ".3f"),
                                      "yes" if ev["collapse"] else "no"] for ev in evidence]))
        lines.append("")
        icm = [ev for ev in evidence if ev["model"] == "icm"][0]
        clu = [ev["restitution"] for ev in evidence if ev["model"] == "cluster"]
        tcs = [ev["restitution"] for ev in evidence if ev["model"] == "tc"]
        for normal in ("hooke", "hertz"):
            soft = [ev for ev in evidence if ev["model"] == normal]
            if soft:
                lines.append(_soft_sphere_line(normal, soft, icm, clu))
        if tcs:
            tcv = [ev["value"] for ev in evidence if ev["model"] == "tc"]
            lines.append(f"- TC model: column restitution {', '.join(f'{x:.3f}' for x in tcs)} for t_c = "
                         f"{', '.join(sci(x) for x in tcv)}: a collision less than t_c after the previous "
                         f"one is elastic, and inside enduring contacts (gaps ~ 0) that is every collision "
                         f"but the first -- the TC model removes the dissipation inside enduring contacts at "
                         f"any t_c, so t_c -> 0 does not recover the hard-sphere impact when the contacts "
                         f"endure.")
    fr = d[(d["method"] == "tc") & d["tc_elastic_fraction"].notna()]
    if len(fr):
        lines.append("- In the vibrated runs the TC model made these fractions of all collisions elastic: " +
                     ", ".join(f"{r.setting}: {pct(r.tc_elastic_fraction)}" for r in fr.itertuples()) + ".")
    lf = d[d["method"].str.startswith("lammps") & d["pair_contact_fraction"].notna()]
    if len(lf):
        lines.append("- LAMMPS: fraction of (sample, pair) with the pair in contact (enduring contacts): " +
                     ", ".join(f"{r.method.split('_')[1]} {r.setting}: {pct(r.pair_contact_fraction)}"
                               for r in lf.itertuples()) + ".")
    lines.append("")
    return lines


def _reference_section(d, ref: Mapping, one_answer: bool | None, lam_ans: Mapping) -> list[str]:
    """Section 4: the scene's reference, and which differences are physics rather than numerics."""
    lines = ["## 4. The reference here", ""]
    lines.append(f"The project treats **{ref['method']} at {ref['setting']['label']}** as the reference for this "
                 f"scene ({'its ladder converged' if ref['converged'] else 'no ladder converged; flagged'}).")
    others = []
    if one_answer is False:
        others.append("the TC model converges (if at all) to another answer; it is a different collision law "
                      "inside enduring contacts, not a finer discretization")
    for m, lc in lam_ans.items():
        if lc.get("measured") and lc["reach"] and lc["reach"][-1] is not True:
            others.append(f"LAMMPS {m.split('_')[1]} at the stiffest kn differs from it: a soft column's impact "
                          f"does not tend to the hard-sphere one as kn grows (the column-drop restitution above "
                          f"is independent of kn: the detachment effect)")
    if others:
        lines.append("Differences that are physics, not numerical error: " + "; ".join(others) + ".")
    st = ran(d, "stepped")
    if len(st):
        f = st.iloc[0]
        lines.append(f"The paper's own stepped scheme at its finest step ({f['setting']}) "
                     f"{'reaches' if _is_true(f['reach']) else 'does **not** reach'} this answer "
                     f"(error {pct(f['primary_error'])}, floor {pct(f['primary_floor'])}, regime {f['regime']}).")
    lines.append("")
    return lines


def verdict(scene_name: str, scene: Scene, description: str, dense: bool, df, profiles, best_doc: Mapping,
            evidence: Sequence[Mapping] | None, criteria: Mapping) -> str:
    """The verdict of one scene (markdown), written from the measurements only.

    ``df``: the CSV rows (:func:`~analysis.studies.accuracy.tables.build_tables`, any scenes), ``profiles``
    the profile rows (or None), ``best_doc`` the scene's best document
    (:func:`~analysis.studies.accuracy.steps.run_best_step`), ``evidence`` the column drops
    (:func:`~analysis.studies.accuracy.evidence.drop_evidence`, or None).
    """
    d = df[df["scene"] == scene_name]
    pr = profiles[profiles["scene"] == scene_name] if profiles is not None else None
    ref = best_doc["reference"]
    lines = _intro(scene_name, scene, description, dense) + _best_section(ref, best_doc["best"], criteria)
    q1, one_answer = _regularizations_section(d, ref)
    lines += q1
    lines += ["### The paper's stepped scheme", "", _ladder_md(d, "stepped", "dt")]
    q2, lam_ans = _lammps_section(d, pr, criteria)
    lines += q2
    lines += _evidence_section(d, evidence)
    lines += _reference_section(d, ref, one_answer, lam_ans)
    return "\n".join(lines)
