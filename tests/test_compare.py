"""`hil compare`: Figs 5.7 and 6.6 reproduce the documented conclusions (flown once, shared),
valid JSON for runs that never settle, verdicts worded from the numbers, and the generated
sections of docs/reproduction.md spliced by one helper."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hil.reports import compare, docsplice
from hil.reports import reproduce as rp


def _strict_json(text: str):
    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_a_step_that_never_settles_has_no_settling_time():
    t = np.linspace(0.0, 10.0, 101)
    m = compare.step_metrics(t, 0.5 * np.ones_like(t), 0.0, 1.0)  # stuck halfway
    assert m["settling_time_s"] is None
    assert compare._settle(m["settling_time_s"]) == "never (within the run)"
    assert compare._settle(float("inf")) == "never (within the run)"  # older JSON
    settled = compare.step_metrics(t, np.where(t < 3.0, 0.0, 1.0), 0.0, 1.0)
    assert settled["settling_time_s"] == pytest.approx(3.0)


def test_compare_json_is_valid_json(tmp_path):
    rows = [{"metrics": {"label": "x", "settling_time_s": None, "iae": float("inf"),
                         "final_error": float("nan"), "overshoot": 0.5}}]
    data = _strict_json(compare.metrics_json(rows, rows))
    assert data["fig_5_7"][0] == {"label": "x", "settling_time_s": None, "iae": None,
                                  "final_error": None, "overshoot": 0.5}


@pytest.fixture(scope="module")
def figs():
    """Figs 5.7 and 6.6 flown once for this module (``hil compare``'s runs)."""
    return compare.fig_5_7(), compare.fig_6_6()


def test_hil_compare_reproduces_the_documented_conclusions(figs):
    from hil.reports.reproduce import DOC_PATH

    r57, r66 = figs
    text = compare.render(r57, r66)
    assert text in DOC_PATH.read_text(), "docs/reproduction.md is stale: run `hil compare`"
    m = {r["metrics"]["label"]: r["metrics"] for r in r57 + r66}
    # Fig 5.7 as the thesis designs it: the fixed-model switched control rings at 2.5 m/s
    assert m["switched, u0 = 2.5"]["overshoot"] > 1.0
    assert m["switched, model at measured u, u0 = 2.5"]["overshoot"] < 0.1
    # Fig 6.6: eta below the (6.15) bound loses to the cascade; eta by the bound wins
    assert m["SIMS, u0 = 2.5 + disturbance"]["iae"] > m["cascaded, u0 = 2.5 + disturbance"]["iae"]
    assert m["SIMS, eta by (6.15), u0 = 2.5 + disturbance"]["iae"] < \
        0.5 * m["cascaded, u0 = 2.5 + disturbance"]["iae"]


def test_main_compare_writes_valid_json(tmp_path, figs, monkeypatch):
    """``main_compare`` on Fig 6.6 alone (its runs: the module's, ``compare.fig_6_6()`` with
    the same defaults; Fig 5.7 must not be flown)."""
    monkeypatch.setattr(compare, "fig_6_6", lambda: figs[1])
    monkeypatch.setattr(compare, "fig_5_7", lambda: pytest.fail("fig 5.7 flown for fig6.6"))
    assert compare.main_compare(str(tmp_path), "fig6.6", doc=False) == 0
    data = _strict_json((tmp_path / "compare.json").read_text())
    assert data["fig_5_7"] == [] and len(data["fig_6_6"]) == 5
    assert any(r["settling_time_s"] is None for r in data["fig_6_6"])  # no Infinity


def _metrics(non, lin, sch, sims, cas, rob):
    def m(label, iae):
        return {"metrics": {"label": label, "iae": iae, "overshoot": 0.1,
                            "settling_time_s": 10.0}}

    r57 = [m("cascaded PD/P, u0 = 2.5", lin), m("switched, u0 = 2.5", non),
           m("switched, model at measured u, u0 = 2.5", sch)]
    r66 = [m("cascaded, u0 = 2.5 + disturbance", cas), m("SIMS, u0 = 2.5 + disturbance", sims),
           m("SIMS, eta by (6.15), u0 = 2.5 + disturbance", rob)]
    return r57, r66


def test_conclusions_say_better_or_worse_as_the_numbers_do():
    c57, c66 = compare.conclusions(*_metrics(non=500, lin=600, sch=550, sims=400, cas=500,
                                             rob=100))
    assert "is better than the cascade" in c57 and "is worse" not in c57
    assert "pitch loop rings" not in c57 and c57.endswith("the conclusion holds here.")
    assert "SIMS does better" in c66 and "does worse" not in c66
    assert "because eta is below" not in c66
    c57, c66 = compare.conclusions(*_metrics(non=700, lin=600, sch=610, sims=3000, cas=500,
                                             rob=100))
    assert "is worse than the cascade" in c57 and "draws level" in c57
    assert "SIMS does worse" in c66
    assert c66.endswith("holds here when eta is designed as (6.15) requires.")
    c57, c66 = compare.conclusions(*_metrics(non=700, lin=600, sch=900, sims=3000, cas=500,
                                             rob=600))
    assert "is still worse than the cascade" in c57 and "draws level" not in c57
    assert c66.endswith("The conclusion does not hold here.")


DOC = f"""# Reproduction

{rp.BEGIN}
old records
{rp.END}

middle text

{compare.BEGIN}
old tables
{compare.END}
tail
"""


def test_each_section_is_spliced_between_its_own_markers(tmp_path):
    doc = tmp_path / "reproduction.md"
    doc.write_text(DOC)
    assert compare.update_doc("new tables\n", path=doc)
    text = doc.read_text()
    assert f"{compare.BEGIN}\nnew tables\n{compare.END}\ntail\n" in text
    assert "old records" in text and "middle text" in text
    assert not compare.update_doc("new tables\n", path=doc)  # unchanged: not rewritten
    assert rp.update_doc([], path=doc)
    text = doc.read_text()
    assert rp.render_markdown([]) in text and "old records" not in text
    assert f"{compare.BEGIN}\nnew tables\n{compare.END}" in text and "middle text" in text
    assert not rp.update_doc([], path=doc)


def test_missing_markers_are_named(tmp_path):
    with pytest.raises(ValueError, match="END"):
        docsplice.splice("<!-- B --> text", "<!-- B -->", "<!-- END -->", "x")
    with pytest.raises(ValueError, match="<!-- B -->"):
        docsplice.splice("<!-- END --> <!-- B -->", "<!-- B -->", "<!-- END -->", "x")
    doc = tmp_path / "d.md"
    doc.write_text("no markers\n")
    with pytest.raises(ValueError, match="d.md"):
        compare.update_doc("x", path=doc)
    fresh = tmp_path / "new.md"
    assert rp.update_doc([], path=fresh)  # a missing doc is created, as before
    assert fresh.read_text().startswith("# Reproduction\n\n" + rp.BEGIN)


def test_an_aborted_run_loses():
    """conclusions() reads each run's completed flag: a run that aborts loses, whatever its
    IAE until the abort. The far-mode setting mu_t = (0.7, 1.0) at 2.5 m/s used to pitch to
    -89 deg and abort at 5.4 s with a quarter of the cascade's IAE (those figures are the
    aborted run below); since the envelope failsafe (FS_PITCH_MAX, issue 14) it no longer
    reaches the model's limit: it completes, surfacing, and loses on its IAE."""
    far = compare.Case("switched, u0 = 2.5", "switched", 2.5, 0.0, {"mu1_t": 0.7, "mu2_t": 1.0})
    (run,) = compare._run_cases("depth", [far], 30.0, 120.0)
    flown = run["metrics"]
    assert flown["completed"] and np.degrees(run["trajectory"].state[:, 4].min()) > -88.0
    assert flown["iae"] > 600  # worse than the cascade's 577 on its own IAE
    m = dict(flown, completed=False, aborted_at_s=5.44, iae=152.0)  # the run as it aborted
    r57, r66 = _metrics(non=500, lin=600, sch=550, sims=400, cas=500, rob=100)
    assert m["iae"] < 600
    r57[1] = {"metrics": m}
    c57, _ = compare.conclusions(r57, r66)
    assert "is worse than the cascade" in c57 and "aborted at 5.4 s" in c57
    assert "it aborted" in c57 and c57.count("the conclusion does not hold here") == 1
    r57, r66 = _metrics(non=500, lin=600, sch=550, sims=400, cas=500, rob=100)
    r66[1]["metrics"].update(completed=False, aborted_at_s=3.0)  # SIMS aborts: loses too
    _, c66 = compare.conclusions(r57, r66)
    assert "SIMS does worse" in c66 and "aborted at 3.0 s" in c66


def test_the_printed_gain_case_flies_k_pz_as_printed():
    case = compare.Case(compare.PRINTED_1_54, "cascaded_pid", 1.54, 0.0,
                        gains={"K_pz": compare.PRINTED_K_PZ})
    ours = compare.Case("cascaded PD/P, u0 = 1.54", "cascaded_pid", 1.54, 0.0)
    printed, designed = (r["metrics"] for r in compare._run_cases("depth", [case, ours], 3.0,
                                                                  20.0))
    assert printed["K_pz"] == -0.7 and designed["K_pz"] != -0.7
    assert printed["K_theta_p"] == designed["K_theta_p"]  # only K_pz changed
    assert printed["iae"] != designed["iae"]
    text = compare._cascade_gains([{"metrics": printed}, {"metrics": designed}])
    assert "K_pz = -0.7000 (printed)" in text and "(pole-ratio rule)" in text
    assert {compare.PRINTED_1_54, compare.PRINTED_2_5} <= {c.label for c in compare.FIG_5_7}
