"""The comparison with the paper: number formatting (analysis.fmt), the verdicts
(analysis.verdicts) on synthetic tables whose answers are known, the page (analysis.report) and
the README blocks generated from a results folder.  No solver runs, no Snakemake."""
from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from campaign_fixture import campaign_tables  # noqa: E402

from analysis import fmt as F  # noqa: E402
from analysis import map_tables as T  # noqa: E402
from analysis import report as R  # noqa: E402
from analysis import verdicts as V  # noqa: E402
from analysis.paper import paper_lambda  # noqa: E402

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_report")

SLICES = ["N~8_e~0.95_e_wall~0.95", "N~10_e~0.95_e_wall~0.95"]


# --------------------------------------------------------------------------- fmt


@pytest.mark.parametrize("x, err, unit, text", [
    (0.03803, 0.00031, "", "0.03803 ± 0.00031"),   # PDG: leading digits 310 -> two digits
    (0.0380, 0.00040, "", "0.0380 ± 0.0004"),      # 400 -> one digit
    (0.0143, 0.0097, "", "0.014 ± 0.010"),          # 970 -> rounds up to 1000, two digits
    (170.3, 22.1, "d", "170 ± 22 d"),
    (-0.0021, 0.004, "", "−0.002 ± 0.004"),
    (2500.0, 170.0, "d", "2500 ± 170 d"),
    (4e-32, 1e-33, "", "(4.00 ± 0.10) × 10⁻³²"),
])
def test_value_with_error(x, err, unit, text):
    assert F.pm(x, err, unit) == text


def test_numbers_and_names():
    assert F.num(1.59e32) == "1.59 × 10³²" and F.num(-2.5e-7) == "−2.50 × 10⁻⁷"
    assert F.num(100.0, 2) == "100" and F.num(12345.0, 2) == "12000" and F.num(63.3, 2) == "63"
    assert F.num(float("inf")) == "∞" and F.num(None) == "–" and F.num(float("nan")) == "–"
    assert F.pm(0.11, None) == "0.11" and F.pm(float("inf"), 1.0) == "∞"
    assert F.scene_name(10, 0.95, 0.95, 0.9, 2.0) == "N = 10, e = e′ = 0.95, ω = 0.9, a = 2.0"
    assert F.scene_name(10, 0.95, 0.9) == "N = 10, e = 0.95, e′ = 0.9"
    assert F.slice_name("N~10_e~0.95_e_wall~0.95") == "N = 10, e = e′ = 0.95"
    assert F.scene_id_name("reference/N~10_e~0.95_e_wall~0.95/omega~0.9_a~2_seed~1") == \
        "N = 10, e = e′ = 0.95, ω = 0.9, a = 2.0, seed = 1 (reference)"


def test_a_lammps_halt_reads_as_one_plain_line():
    """The raw halt message (with its '|' that split a results table) becomes words."""
    raw = ("scene quasi2d_N10_w1_a6_e0.7_ew0.7_lammps_s1: LAMMPS failed: ERROR: Fix halt condition for "
           "fix-id plate_guard met on step 1153432 with value 0.20203352919776307 (log: x/log.lammps; last "
           "output: ERROR: Fix halt condition for fix-id plate_guard met on step 1153432 with value "
           "0.20203352919776307 |  (src/src/fix_halt.cpp:313) | Last input line: run 5)")
    assert F.failure(raw) == "LAMMPS stopped by the bead–plate overlap guard at step 1153432 (overlap 0.20 d)"
    assert F.failure(raw.replace("plate_guard", "pair_guard")).startswith("LAMMPS stopped by the bead–bead")
    assert F.failure("atoms lost | 3 (log: a/b)") == "atoms lost / 3"
    assert F.failure(None) == "no reason recorded"


# --------------------------------------------------------------------------- verdicts


@pytest.fixture(scope="module")
def tables():
    scenes, profiles = campaign_tables()
    maps = {sl: T.map_table(scenes, profiles, sl, grids=["maps"]) for sl in SLICES}
    mx = T.maxima_table(list(maps.values()))
    cells = pd.concat(list(maps.values()), ignore_index=True)
    fits = T.lambda_fit_table(mx, cells, min_points=3)
    atlas = T.atlas_table(scenes, profiles, ["atlas"])
    cross = T.crosscheck_table(scenes, ["crosscheck"], profiles)
    df = V.frame(V.compare(scenes, mx, fits, atlas, cross, maps))
    return dict(scenes=scenes, maps=maps, mx=mx, fits=fits, atlas=atlas, cross=cross, df=df, cells=cells)


def _verdict(df, cid):
    r = df[df["id"] == cid]
    assert len(r) == 1, f"{cid}: {len(r)} rows"
    return r.iloc[0]


def test_verdicts_follow_their_rules(tables):
    df = tables["df"]
    assert list(df.columns) == V.COLUMNS and set(df["verdict"]) <= set(V.VERDICTS)
    # both maps have T and 2T cells (the failed 2T cell of N = 10 aside)
    assert _verdict(df, "regular_N~8_e~0.95_e_wall~0.95")["verdict"] == "agrees"
    assert _verdict(df, "regular_N~10_e~0.95_e_wall~0.95")["verdict"] == "differs"
    # one maximum per map: too few for the paper's line
    assert _verdict(df, "lambda_line")["verdict"] == "inconclusive" and _verdict(df, "lambda_line")["value"] == 2
    # lambda = 2 pi / beta with beta ~ 0.02: far above the paper's line at a omega ~ 2..3.6
    sig = T.significant_cells(tables["cells"])
    pos = paper_lambda(sig["a_omega"]) > 0
    ratio = np.median(sig["lambda"][pos] / paper_lambda(sig["a_omega"][pos]))
    r = _verdict(df, "lambda_scale")
    assert r["verdict"] == "differs" and r["value"] == pytest.approx(ratio)
    # the exponential is exact except for one bumped cell per map; the two rigid blocks (resting
    # columns, the same σᵢ for every bead) are not tested, and the row says so
    r = _verdict(df, "exponential_chi2")
    ok = tables["cells"][tables["cells"]["status"] == "ok"]
    tested = ok[~ok["rigid"].astype(bool)]
    assert len(ok) - len(tested) == 2 and "2 rigid-block cells" in r["ours"]
    assert r["value"] == pytest.approx((len(tested) - 2) / len(tested)) and r["verdict"] == "agrees"
    # the LAMMPS top bead is 1.6 x the reference's: beta agrees, the whole profile does not
    assert _verdict(df, "crosscheck_beta_1_2.25")["verdict"] == "agrees"
    assert _verdict(df, "crosscheck_profile_1_2.25")["verdict"] == "differs"


def test_findings_come_from_the_verdicts(tables):
    df = tables["df"]
    lines = R.findings(df)
    assert 4 <= len(lines) <= 6
    c = R.counts(df)
    assert lines[0].startswith(f"Of {sum(c.values())} claims of the paper tested here")
    assert "β at 1 of 1 cross-check points" in lines[-1] and "profile (bead-by-bead χ²) at 0 of 1" in lines[-1]
    flipped = df.copy()
    flipped.loc[flipped["id"] == "crosscheck_profile_1_2.25", "verdict"] = "agrees"
    assert "at 1 of 1" in R.findings(flipped)[-1].split("profile")[1]


def test_comparison_page(tables, tmp_path):
    t = tables
    png = tmp_path / "beta_maxima.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\nfake")
    page = R.render_html(t["df"], scenes=t["scenes"], crosscheck=t["cross"], atlas=t["atlas"], campaign="fixture",
                         crit={"solid_gap": 0.35}, figures={"beta_maxima": str(png)})
    assert "+-" not in page and "±" in page
    assert page.index("class='summary'") < page.index("Claim by claim")  # the count first
    assert "#c0392b" in page and "#1a7f37" in page  # verdicts coloured
    visible = re.sub(r"<[^>]+>", " ", page.split("id='scenes'")[0])  # the text a reader sees
    assert "N = 10, e = e′ = 0.95" in visible and "N~10_e~" not in visible
    assert "data:image/png;base64," in page and "href='#fig-beta_maxima'" in page
    # every link is to an anchor of the page itself: it works in comparison.html and inside the
    # Snakemake report, which embeds the page as a data: URL
    hrefs = re.findall(r"href='([^']*)'", page)
    ids = set(re.findall(r"id='([^']*)'", page))
    assert hrefs and all(h.startswith("#") and h[1:] in ids for h in hrefs), [h for h in hrefs if h[1:] not in ids]
    assert "{'" not in page  # no Python dicts
    failed = t["scenes"][t["scenes"]["status"] != "ok"]["scene_id"].iloc[0]
    assert failed in page  # the failed scene is listed (by its id, next to its physics)


# --------------------------------------------------------------------------- README blocks


def _results_dir(tables, root):
    (root / "figures").mkdir(parents=True)
    tables["df"].to_csv(root / "comparison.csv", index=False)
    for sl, m in tables["maps"].items():
        m.to_csv(root / "figures" / f"beta_map_{sl}.csv", index=False)
    tables["atlas"].to_csv(root / "figures" / "regime_atlas.csv", index=False)
    return root


def _readme(path):
    text = "# Title\n\n" + "".join(
        f"{R.BEGIN.format(name=n)}\nstale\n{R.END.format(name=n)}\n\nhand-written text\n\n" for n in ("findings", "results"))
    path.write_text(text)
    return path


def test_readme_blocks_are_generated_and_checked(tables, tmp_path, capsys):
    res = _results_dir(tables, tmp_path / "results" / "default")
    readme = _readme(tmp_path / "README.md")
    args = ["readme", "--results", str(res), "--readme", str(readme)]
    assert R.main(args + ["--check"]) == 1  # stale
    assert R.main(args) == 0
    text = readme.read_text()
    assert "stale" not in text and text.count("hand-written text") == 2
    for line in R.findings(tables["df"])[1:5]:
        assert f"- {line}" in text
    for _, r in tables["df"].iterrows():
        assert f"**{F.verdict_word(r['verdict'])}**: {r['claim']}." in text
    assert R.main(args + ["--check"]) == 0
    # a verdict that changes in the results makes the check fail
    df = tables["df"].copy()
    df.loc[df["id"] == "lambda_scale", "verdict"] = "agrees"
    df.to_csv(res / "comparison.csv", index=False)
    assert R.main(args + ["--check"]) == 1
    assert R.main(["readme", "--results", str(tmp_path / "nowhere"), "--readme", str(readme)]) == 2


def test_generated_blocks_go_to_the_page_that_holds_their_markers(tables, tmp_path):
    """The findings live on the README's first screen, the claim-by-claim results on a docs page:
    each block is written into the file with its markers, checked there, and a block found in no
    page is an error that writes nothing."""
    res = _results_dir(tables, tmp_path / "results" / "default")
    block = lambda n: f"{R.BEGIN.format(name=n)}\nstale\n{R.END.format(name=n)}\n"  # noqa: E731
    readme, page = tmp_path / "README.md", tmp_path / "findings.md"
    readme.write_text("# Title\n\n" + block("findings") + "\nmore\n")
    page.write_text("# Results\n\n" + block("results"))
    args = ["readme", "--results", str(res), "--readme", str(readme), str(page)]
    assert R.main(args) == 0 and R.main(args + ["--check"]) == 0
    assert R.findings(tables["df"])[1] in readme.read_text() and "**" not in readme.read_text()
    assert all(f"{r['claim']}." in page.read_text() for _, r in tables["df"].iterrows())
    page.write_text(page.read_text().replace("Ours:", "Ours (edited):", 1))
    assert R.main(args + ["--check"]) == 1  # a hand edit inside a block is caught
    before = readme.read_text()
    page.write_text("# Results, without markers\n")
    assert R.main(args) == 2 and readme.read_text() == before


def test_optional_studies_enter_the_report_only_when_they_were_run(tmp_path):
    """report_all asks for the final files of the accuracy and quasi-2D rules only when they all
    exist (outputs, or the inputs of a target rule without outputs); it never runs a study."""
    from types import SimpleNamespace as NS

    done, missing = tmp_path / "summary.md", tmp_path / "comparison.csv"
    done.write_text("x")
    rules = NS(accuracy_cost=NS(output=[], input=[str(done)]),
               quasi2d=NS(output=[str(missing)], input=[]))
    assert R.existing_outputs(rules, ("accuracy_cost", "quasi2d", "no_such_rule")) == [str(done)]
    missing.write_text("y")
    assert R.existing_outputs(rules, ("accuracy_cost", "quasi2d")) == [str(done), str(missing)]


def test_generated_text_is_unicode(tables, tmp_path):
    """No "+-", "chi2", " x " (for ×), "a omega" or "(43x)" in the page, the findings or the blocks."""
    from figure_checks import ascii_problems

    t = tables
    res = _results_dir(t, tmp_path / "results" / "default")
    page = R.render_html(t["df"], scenes=t["scenes"], crosscheck=t["cross"], atlas=t["atlas"], campaign="fixture")
    blocks = R.readme_blocks(res)
    text = "\n".join([re.sub(r"<[^>]+>", " ", page), *R.findings(t["df"]), *blocks.values()])
    assert ascii_problems(text) == []


def test_the_exponential_verdict_is_a_model_comparison_that_leaves_rigid_blocks_out():
    """Hand-built cells: 9 preferred, 1 rejected, 5 rigid blocks: 90 % of the 10 compared cells, agrees;
    the rigid cells are counted apart, the half-column factor is the median over cells with beta > 2 sigma."""
    import pandas as pd

    from analysis import maps as M
    from analysis import verdicts as V

    st = [M.EXP_PREFERRED] * 9 + [M.EXP_REJECTED] + [M.EXP_RIGID] * 5
    cells = pd.DataFrame(dict(status="ok", exp_model=st, regime=["irregular"] * 10 + ["T"] * 5,
                              Gamma=[2.0] * 10 + [1.0] * 5, beta=[0.05] * 10 + [1e-16] * 5,
                              beta_total_err=[0.001] * 10 + [1e-15] * 5, half_ratio=[2.0] * 5 + [4.0] * 5 + [np.nan] * 5,
                              **{"lambda": [2 * np.pi / 0.05] * 10 + [np.inf] * 5}))
    r = {x["id"]: x for x in V.exponential_claims(None, cells)}["exponential"]
    assert r["verdict"] == "agrees" and r["value"] == pytest.approx(0.9)
    assert "in 9 of 10 map cells" in r["ours"] and "5 rigid-block cells" in r["ours"]
    assert "reject the exponential (Δχ² > 6.63) in 1 (irregular 1" in r["ours"]
    assert "gives a β 3 times the upper half's" in r["ours"]
    cells.loc[8, "exp_model"] = M.EXP_CURVED
    r = {x["id"]: x for x in V.exponential_claims(None, cells)}["exponential"]
    assert r["verdict"] == "differs" and r["value"] == pytest.approx(0.8)


def test_the_half_column_beta_stands_beside_every_lambda_of_the_maxima():
    import pandas as pd

    from analysis import verdicts as V

    mx = pd.DataFrame(dict(N=[10, 12], omega=[1.0, 1.1], a=[3.0, 3.2], a_omega=[3.0, 3.52],
                           **{"lambda": [20.0, 30.0], "lambda_err": [2.0, 3.0]},
                           beta_lower=[0.5, np.nan], beta_upper=[0.25, 0.2]))
    ours = V.lambda_point_claims(mx)[0]["ours"]
    first, second = ours.split("; ")
    assert first.endswith("β of the lower / upper half of beads 3..N−2 0.5 / 0.25")
    assert "half" not in second  # no lower-half beta: nothing invented


def test_the_shift_of_the_maxima_is_judged_by_students_t():
    """Three maxima per N: the means' standard errors have 2 degrees of freedom each, 4 together
    (Welch–Satterthwaite), so 2σ is t_4(97.7 %) = 2.87 standard errors, not 2."""
    import math

    import pandas as pd
    from scipy import stats

    from analysis import verdicts as V

    def shift(upper):
        mx = pd.DataFrame(dict(N=[10] * 3 + [12] * 3, a_omega=[2.0, 2.2, 2.4] + upper))
        return {r["id"]: r for r in V.maxima_claims(mx.assign(omega=1.0, a=mx["a_omega"]))}["maxima_shift"]["verdict"]

    k = stats.t.ppf(stats.norm.cdf(2), 4)
    se = math.hypot(0.2 / math.sqrt(3), 0.2 / math.sqrt(3))
    assert shift([2.35, 2.55, 2.75]) == "inconclusive"  # 2.14 standard errors: more than 2, less than 2.87
    d = (k + 0.05) * se
    assert shift([2.0 + d, 2.2 + d, 2.4 + d]) == "agrees"
    assert shift([2.0 - d, 2.2 - d, 2.4 - d]) == "differs"


def test_no_fig3_sentence_when_no_fig3_point_is_in_the_campaign():
    """A campaign without the paper's Fig. 3 points (examples/small_campaign.yaml) once read "as the
    paper says at 0 of 0"; the sentence is left out, and the maps' one stays."""
    rows = [dict(id="fig3_a", verdict="inconclusive", ours="not in this campaign"),
            dict(id="regular_N~10", verdict="differs", ours="T cells: 0")]
    df = pd.DataFrame(rows)
    assert R._regime_line(df) == ["Regular motion with both periods T and 2T appears in 0 of 1 (ω, a) maps."]
    assert R._regime_line(df.iloc[:1]) == []


def test_a_marker_quoted_inside_a_line_is_no_marker(tmp_path):
    """docs/paper/findings.md includes the README's findings with a MyST include whose
    `:start-after:` / `:end-before:` quote the markers; the generator once took those quotes for
    the block and wrote the findings over the directive.  Only marker lines count."""
    from analysis.blocks import BEGIN, END, find_marker, update_blocks

    b, e = BEGIN.format(name="findings"), END.format(name="findings")
    page = tmp_path / "p.md"
    directive = f"```{{include}} ../README.md\n:start-after: {b}\n:end-before: {e}\n```\n"
    page.write_text(directive + f"\n{b}\nold\n{e}\n", encoding="utf-8")
    assert find_marker(page.read_text(), b) == len(directive) + 1
    assert update_blocks([page], {"findings": (b, e, "new")}) == [page]
    assert page.read_text() == directive + f"\n{b}\nnew\n{e}\n"
    only_quoted = tmp_path / "q.md"
    only_quoted.write_text(directive, encoding="utf-8")
    with pytest.raises(ValueError):
        update_blocks([only_quoted], {"findings": (b, e, "new")})
