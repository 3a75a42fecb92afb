"""``selfhelp reproduce`` on the tiny scenario: results, report and figures."""

from __future__ import annotations

import json


def test_reproduce_writes_results_report_and_figures(tiny_scenario, tiny_cache, tmp_path):
    from selfhelp_env.experiment import run_experiment

    out = tmp_path / "out"
    res = run_experiment("tiny", seed=0, n_seeds=1, out=out, cache=tiny_cache, progress=False, random_repeats=2)
    data = json.loads((out / "results.json").read_text())
    report = (out / "report.md").read_text()
    assert data["aggregate"]["cycles"] == [0, 1, 2, 3]
    assert "Max precision" in report and "random set" in report
    assert not res["figure_data"].get("errors"), res["figure_data"].get("errors")
    for name in ("fig3_gibbs_convergence.png", "fig4_model_selection.png", "fig5_topic_patches.png",
                 "fig6_retrieval.png", "fig7_novelty.png", "fig8_pr_curves.png"):
        assert (out / name).stat().st_size > 1000, name
