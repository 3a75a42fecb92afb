"""``selfhelp reproduce`` on the tiny scenario: the runs and controls, the statistics, the files
it writes (also on a full disk), and its argument checks (which must fail before any work and create nothing)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from selfhelp_env import cli
from selfhelp_env.evolution import SamplingSetEvolution
from selfhelp_env.experiment import analysis, reproduce, runs
from selfhelp_env.experiment.figdata import figure_sweeps
from selfhelp_env.world import WorldConfig

# ----------------------------------------------------------------------------------------------
# statistics


def test_bootstrap_verdicts():
    rng = np.random.default_rng(0)
    up = analysis.claim(0.05 + 0.01 * rng.standard_normal(10), np.zeros(10))
    assert up["verdict"] == "holds" and 0 < up["ci_low"] < up["diff_mean"] < up["ci_high"]
    assert up["method"] == "BCa" and up["n_seeds"] == 10 and len(up["per_seed"]) == 10
    down = analysis.claim(np.zeros(10), 0.05 + 0.01 * rng.standard_normal(10))
    assert down["verdict"] == "reversed" and down["ci_high"] < 0
    flat = analysis.claim([-0.02, -0.01, 0.0, 0.01, 0.02, -0.015, 0.015, 0.005, -0.005, 0.0], np.zeros(10))
    assert flat["ci_low"] < 0 < flat["ci_high"] and flat["verdict"] == "not shown"
    few = analysis.claim([0.3, 0.4], [0.0, 0.0])  # large but only two seeds: no interval
    assert few["ci_low"] is None and few["ci_high"] is None and few["verdict"] == "not shown"
    same = analysis.claim([0.1] * 4, [0.0] * 4)
    assert same["ci_low"] == pytest.approx(0.1) == same["ci_high"]
    with pytest.raises(ValueError, match="non-finite"):
        analysis.claim([np.nan, 0, 0], [0, 0, 0])


def test_mc_error_is_the_standard_error_of_the_mean_difference():
    reps = [np.array([0.0, 1.0, 2.0, 3.0]), np.array([1.0, 1.0, 1.0, 5.0])]
    want = math.sqrt(np.var(reps[0], ddof=1) / 4 + np.var(reps[1], ddof=1) / 4) / 2
    assert analysis.mc_error(reps) == pytest.approx(want)
    assert analysis.mc_error(None) == 0.0
    c = {"ci_low": 0.0, "ci_high": 0.6, "mc_error": 0.09}
    assert analysis.mc_ok(c) is True and analysis.mc_ok({**c, "mc_error": 0.11}) is False
    assert analysis.mc_ok({**c, "ci_low": None, "ci_high": None}) is None


# ----------------------------------------------------------------------------------------------
# runs and controls on the tiny scenario


def test_run_variant_is_algorithm_1(tiny_scenario):
    arrays = tiny_scenario.evolution_arrays()
    cfg = tiny_scenario.config.evolution
    run = runs.run_variant(arrays, cfg, "most_novel", np.random.default_rng([0, 1]), initial=[3])
    evo = SamplingSetEvolution(arrays, cfg)
    g = np.random.default_rng([0, 1])
    evo.reset(g, initial=[3])
    manual = [evo.step(rng=g).metrics.summary() for _ in range(cfg.n_cycles)]
    assert len(run.metrics) == cfg.n_cycles + 1 and run.sampling_sets[0].tolist() == [3]
    for got, want in zip(run.metrics[1:], manual, strict=True):
        assert {k: got[k] for k in want} == want
    assert np.array_equal(run.sampling_sets[-1], evo.sampling_set)
    assert json.loads(json.dumps(run.to_dict()))["sampling_set"] == evo.sampling_set.tolist()
    assert run.sizes.tolist() == [m["sampling_set_size"] for m in run.metrics]
    # random queries: k images of the observed section, reproducible under the same stream
    rq = runs.run_variant(arrays, cfg, "random", np.random.default_rng([0, 3, 0]), initial=[3])
    rq2 = runs.run_variant(arrays, cfg, "random", np.random.default_rng([0, 3, 0]), initial=[3])
    sections = np.asarray(arrays.route_sections)
    for c, q in enumerate(rq.queries):
        assert q.size == min(cfg.k_novel, int((sections == c).sum())) and (sections[q] == c).all()
    assert [q.tolist() for q in rq.queries] == [q.tolist() for q in rq2.queries]
    assert [q.tolist() for q in rq.queries] != [q.tolist() for q in run.queries]
    with pytest.raises(ValueError, match="query_rule"):
        runs.run_variant(arrays, cfg, "clever", 0)


def test_random_sets_have_the_size_and_do_not_depend_on_batching(tiny_scenario):
    ev = runs.evaluator(tiny_scenario)
    keys = ("sampling_set_size", runs.HEADLINE_METRIC, runs.ROUTE_FIT)
    all4 = runs.random_set_values(ev, [1, 7, 20], keys, seed=5, repeats=range(4))
    parts = np.concatenate([runs.random_set_values(ev, [1, 7, 20], keys, 5, range(2)),
                            runs.random_set_values(ev, [1, 7, 20], keys, 5, range(2, 4))])
    assert all4.shape == (4, 3, 3) and np.array_equal(all4, parts)
    assert (all4[:, :, 0] == [1, 7, 20]).all()
    assert np.ptp(all4[:, 1, 1]) > 0  # different repeats are different sets
    whole = runs.whole_repository(ev).summary()
    assert whole["sampling_set_size"] == ev.arrays.n_repository


def test_lam_mu_variants_recompute_the_retrieval_matrix(tiny_scenario):
    arrays = tiny_scenario.evolution_arrays()
    tc = tiny_scenario.config.topics
    assert runs.variant_arrays(tiny_scenario, arrays) is arrays
    other = runs.variant_arrays(tiny_scenario, arrays, lam=0.0, mu=1000.0)
    lp, lp0 = other.route_repo_log_perplexity, arrays.route_repo_log_perplexity
    assert lp.shape == lp0.shape and np.isfinite(lp).all() and not np.allclose(lp, lp0)
    assert np.array_equal(other.route_loc_loglik, arrays.route_loc_loglik)
    labels = [v.label for v in reproduce.secondary_variants(tiny_scenario.config.evolution, tc)]
    assert any("Wei & Croft" in x for x in labels) and sum("(preset)" in x for x in labels) == 3


@pytest.fixture(scope="module")
def seed_runs(tiny_scenario):
    """Four runs on the tiny scenario with different random streams (standing in for seeds, so no
    other world is rendered), 2 random repeats each, as published and under a budget of 6 images."""
    return [reproduce.run_seed(tiny_scenario, s, random_repeats=2, budget=6) for s in range(4)]


def _control_values(s, name):
    return s.budgeted.__dict__[name[len("budget_"):]] if name.startswith("budget_") else s.__dict__[name]


def test_the_smallest_effect_that_matters():
    assert analysis.effect("holds", 0.005, 0.02) == "reached" and analysis.effect("holds", 0.004, 0.02) == "not reached"
    assert analysis.effect("reversed", -0.03, -0.006) == "reached" and analysis.effect("reversed", -0.03, -0.001) == "not reached"
    assert analysis.effect("not shown", -0.01, 0.01) == "not shown"
    assert analysis.fmt_claim(analysis.claim([0.5, 0.52, 0.51, 0.53], [0.4, 0.41, 0.42, 0.40])).endswith("holds, 0.5 reached")


def test_claims_and_adaptive_repeats(seed_runs):
    claims = reproduce.controls(seed_runs)
    assert json.loads(json.dumps(seed_runs[0].to_dict()))["seed"] == 0
    assert set(claims) == set(analysis.CLAIMS) | set(analysis.BUDGET_CLAIMS)
    pool = seed_runs[0].oracle_pool  # the tiny journey's own district kinds in the repository
    assert pool.size > 0
    assert all(s.budgeted.evolved.sizes.max() <= 6 < s.evolved.sizes[-1] for s in seed_runs)
    assert all(s.oracle_set.shape[1] == len(s.keys) for s in seed_runs)
    for per_metric in claims.values():
        assert runs.HEADLINE_METRIC in per_metric and "tolerant_recall_at_99" in per_metric and "recall_at_100" in per_metric
        for c in per_metric.values():
            assert set(c) >= {"diff_mean", "ci_low", "ci_high", "per_seed", "mc_error", "verdict"}
            assert c["diff_mean"] == pytest.approx(np.mean(c["per_seed"]))
    for name in ("rise", "whole_repository", "budget_rise", "budget_whole_repository"):  # deterministic controls
        assert all(c["mc_error"] == 0 for c in claims[name].values())
    for c in claims["random_set"].values():  # the verdict says whether the smallest effect that matters is reached
        assert c["min_effect"] == analysis.MIN_EFFECT and c["effect"] in ("reached", "not reached", "not shown")
    assert claims["random_set"][runs.HEADLINE_METRIC]["mc_error"] > 0
    k = seed_runs[0].keys.index(runs.HEADLINE_METRIC)
    s0 = seed_runs[0]
    assert claims["random_set"][runs.HEADLINE_METRIC]["per_seed"][0] == pytest.approx(
        s0.evolved.final(runs.HEADLINE_METRIC) - s0.random_set[:, k].mean())
    done = reproduce.add_repeats(seed_runs, start=2, cap=8)
    assert set(done) >= {"random_set", "random_queries", "budget_random_set", "budget_random_queries"}
    for name, d in done.items():
        assert d["repeats"] in (2, 4, 8) and (d["mc_below_third_of_half_width"] or d["repeats"] == 8)
        # an oracle set that is the whole pool is drawn once
        assert all(_control_values(s, name).shape[0] in (d["repeats"], 1) for s in seed_runs)
    after = reproduce.controls(seed_runs)
    for name, d in done.items():
        if d["mc_below_third_of_half_width"]:
            assert all(analysis.mc_ok(c) is not False for c in after[name].values())


def test_reproduce_writes_results_report_and_figures(tiny_scenario, tiny_cache, tmp_path):
    out = tmp_path / "out"
    res = reproduce.run_experiment("tiny", seeds=(0,), out=out, cache=tiny_cache, progress=False, random_repeats=2,
                            max_random_repeats=4, command="selfhelp reproduce --preset tiny --seeds 0-0",
                            repository_sizes=(60, 120))
    data = json.loads((out / "results.json").read_text())
    assert data["command"] == "selfhelp reproduce --preset tiny --seeds 0-0"
    assert data["headline_metric"] == runs.HEADLINE_METRIC
    for name in analysis.CLAIMS:
        for key in ("max_precision", "average_precision", "recall_at_100", "recall_at_99",
                    "tolerant_max_precision", "tolerant_average_precision", "tolerant_recall_at_100",
                    "tolerant_recall_at_99"):
            c = data["claims"][name][key]
            assert c["ci_low"] is None and c["verdict"] == "not shown"  # one seed: nothing is shown
    assert data["per_cycle"]["cycles"] == list(range(WorldConfig.from_preset("tiny").n_sections + 1))
    peak = data["timings"]["peak_rss_mb"]["0"]  # the peak memory after the journey, per process kind
    assert set(peak) == {"self", "children"} and 50 < peak["self"] < 64_000 and peak["children"] >= 0
    assert f"| {peak['self']:,.0f} / {peak['children']:,.0f} |" in (out / "report.md").read_text()
    assert {r["group"] for r in data["secondary"]} == {"temperature", "lam", "mu"}
    sweep = data["repository_size_sweep"]  # at the whole repository: the budgeted run's own oracle claim
    assert [r["n_repository"] for r in sweep["sizes"]] == [60, 120] and sweep["sizes"][1]["budget"] == data["budget"]
    assert sweep["sizes"][1]["oracle_minus_budgeted"]["per_seed"] == pytest.approx(
        [-d for d in data["claims"]["budget_oracle_set"][runs.HEADLINE_METRIC]["per_seed"]], abs=1e-15)
    assert "## Repository-size sweep" in (out / "report.md").read_text() and "size_sweep" in data["timings"]
    report = (out / "report.md").read_text()
    claims_section = report.split("## Per cycle")[0]
    assert "| not shown |" in claims_section and "| holds |" not in claims_section
    fd = res["figure_data"]
    assert not fd.get("errors"), fd.get("errors")
    sweeps = set(fd["fig34_sweeps"].values())
    assert len(fd["fig34_sweeps"]) >= 5 and sweeps == {figure_sweeps("tiny", tiny_scenario.config.topics)}
    for name in ("fig3_gibbs_convergence.png", "fig4_model_selection.png", "fig5_topic_patches.png",
                 "fig6_retrieval.png", "fig7_novelty.png", "fig8_pr_curves.png", "secondary_sweeps.png",
                 f"{runs.HEADLINE_METRIC}_per_cycle.png"):
        assert (out / name).stat().st_size > 1000, name
    # one per-cycle figure, of the headline metric (strict max precision is 1.0 in every cycle on world v3)
    assert [n for n in data["figures"] if n.endswith("_per_cycle.png")] == [f"{runs.HEADLINE_METRIC}_per_cycle.png"]
    assert fd["per_cycle_bands"]["metric"] == runs.HEADLINE_METRIC and fd["per_cycle_bands"]["n_seeds"] == 1
    assert not list(out.glob(".*tmp"))
    from selfhelp_env.experiment.report import readme_table

    table = readme_table({"tiny, 1 seed": data})
    assert "| beats a random set of equal size | tolerant average precision | " in table and data["command"] in table


# ----------------------------------------------------------------------------------------------
# argument checks: exit 2, one line, before any work, nothing created


@pytest.mark.parametrize("extra, message", [
    (["--temperature", "-1"], "--temperature"),
    (["--temperature", "nan"], "--temperature"),
    (["--temperature", "1e308"], "--temperature"),
    (["--seeds", "0"], "seeds"),
    (["--seeds", "x-y"], "seeds"),
    (["--random-repeats", "1"], "--random-repeats"),
    (["--random-repeats", "50", "--max-random-repeats", "40"], "--max-random-repeats"),
    (["--max-random-repeats", "1000000000000"], "GiB"),
    (["--cache-dir", "/proc/selfhelp-cache"], "--cache-dir"),
    (["--route", "/nonexistent-route"], "--repository"),
    (["--repository-sizes", "2000"], "--repository-sizes"),
    (["--repository-sizes", "100,30000"], "--repository-sizes holds 30,000"),
    (["--repository", "/nonexistent-repo", "--route", "/nonexistent-route"], "not an existing folder"),
])
def test_bad_arguments_fail_before_any_work(extra, message, tmp_path, capsys, monkeypatch):
    from selfhelp_env import cli
    from selfhelp_env.scenario import Scenario

    monkeypatch.setattr(Scenario, "build", lambda *a, **k: pytest.fail("work started before the checks"))
    out = tmp_path / "out"
    assert cli.main(["reproduce", "--preset", "tiny", "--out", str(out), "--no-progress", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not out.exists()


@pytest.mark.parametrize("kind", ["empty", "file", "unwritable"])
def test_bad_out_fails_before_any_work(kind, tmp_path, capsys, monkeypatch):
    from selfhelp_env import cli
    from selfhelp_env.scenario import Scenario

    monkeypatch.setattr(Scenario, "build", lambda *a, **k: pytest.fail("work started before the checks"))
    out = {"empty": "", "file": str(tmp_path / "f.txt"), "unwritable": "/proc/selfhelp-out"}[kind]
    if kind == "file":
        (tmp_path / "f.txt").write_text("x")
    assert cli.main(["reproduce", "--preset", "tiny", "--out", out, "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--out" in err and len(err.splitlines()) == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == (["f.txt"] if kind == "file" else [])


def test_fig5_picks_the_topics_most_specific_to_a_style():
    from selfhelp_env.experiment.figdata import specific_topics

    styles = np.array(["a"] * 4 + ["b"] * 4 + ["c"] * 2)
    theta = np.full((10, 3), 1 / 3)
    theta[:4] = [0.1, 0.1, 0.8]  # topic 2 marks style a (lift 0.6)
    theta[4:8] = [0.6, 0.2, 0.2]  # topic 0 marks style b (smaller lift)
    got = specific_topics(theta, styles)
    assert [(s, t) for s, t, _ in got] == [("a", 2), ("b", 0)] and got[0][2] > got[1][2] > 0
    assert specific_topics(theta, np.array(["x"] * 10)) == []


# ----------------------------------------------------------------------------------------------
# the per-cycle and secondary figures: their data, and bands that surround the line they name


def _bands_surround_their_lines(ax) -> int:
    """Every band of ``ax`` (a fill labelled ``<line label>: paired 95 % interval``) has the colour
    of the line of that label and contains the line at every x where it is drawn; returns how many
    bands there are."""
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import to_rgb

    from selfhelp_env.figures import BAND_SUFFIX

    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    bands = [c for c in ax.collections if isinstance(c, PolyCollection) and str(c.get_label()).endswith(BAND_SUFFIX)]
    for band in bands:
        name = str(band.get_label())[: -len(BAND_SUFFIX)]
        assert name in lines, f"band {band.get_label()!r} names no line of {sorted(lines)}"
        line = lines[name]
        assert np.allclose(to_rgb(np.asarray(band.get_facecolor())[0]), to_rgb(line.get_color())), name
        verts = np.concatenate([p.vertices for p in band.get_paths()])
        covered = 0
        for x, y in zip(np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float), strict=True):
            at = verts[np.isclose(verts[:, 0], x), 1]
            if at.size:
                covered += 1
                assert at.min() - 1e-12 <= y <= at.max() + 1e-12, (name, x, y, at.min(), at.max())
        assert covered, name
    return len(bands)


def test_per_cycle_figure_shows_the_headline_of_both_versions_with_paired_bands(seed_runs):
    from selfhelp_env import figures
    from selfhelp_env.experiment.figdata import cycle_bands

    head = runs.HEADLINE_METRIC
    data = cycle_bands(seed_runs, head)
    assert data["metric"] == head and data["n_seeds"] == len(seed_runs)
    pc = reproduce.per_cycle(seed_runs)
    pub, bud = data["versions"]["as published"], data["versions"]["under the budget (B = 6)"]
    assert np.allclose(pub["algorithm_1"], pc["evolved"][head]) and np.allclose(bud["algorithm_1"], pc["budgeted"][head])
    assert np.allclose(pub["controls"]["random set, same size"]["mean"], pc["random_set"][head])
    assert np.allclose(pub["controls"]["random queries"]["mean"], pc["random_queries"][head])
    assert max(bud["sampling_set_size"]) <= 6 < max(pub["sampling_set_size"])
    k = seed_runs[0].keys.index(head)
    # the interval is the paired one over seeds of Algorithm 1 minus the control, at each cycle
    d = [s.budgeted.evolved.vector(s.keys, 2)[k] - s.budgeted.random_queries[:, 2, k].mean() for s in seed_runs]
    lo, hi, _ = analysis.bootstrap_interval(d)
    rq = bud["controls"]["random queries"]
    assert (rq["ci_low"][2], rq["ci_high"][2]) == (pytest.approx(lo, abs=1e-12), pytest.approx(hi, abs=1e-12))
    assert rq["band_low"][2] == pytest.approx(bud["algorithm_1"][2] - hi)
    for v in (pub, bud):
        assert set(v["controls"]) == {"random set, same size", "random queries", "whole repository"}
        for c in v["controls"].values():
            assert all(lo_ <= m + 1e-12 and m <= hi_ + 1e-12
                       for lo_, m, hi_ in zip(c["band_low"], c["mean"], c["band_high"], strict=True) if lo_ is not None)
        assert v["oracle_final"] is not None and v["oracle_final"]["ci_low"] is not None
    json.dumps(data, allow_nan=False)  # plain, finite numbers (None where there is no interval)
    fig = figures.fig_cycle_bands(data)
    try:
        axes = fig.get_axes()
        assert len(axes) == 2 and [a.get_title() for a in axes] == ["as published", "under the budget (B = 6)"]
        assert axes[0].get_ylabel() == head.replace("_", " ")
        assert sum(_bands_surround_their_lines(a) for a in axes) == 6  # three controls in each panel
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_secondary_sweeps_band_surrounds_the_line_its_legend_names():
    from selfhelp_env import figures

    def row(group, label, ev, diff, lo, hi):
        return {"group": group, "label": label, "final": {"m": ev},
                "random_set": {"m": {"diff_mean": diff, "ci_low": lo, "ci_high": hi}}}

    # Algorithm 1 clearly ahead: the interval of the difference lies above 0
    rows = [row("tau", f"tau = {t}", 0.5 + 0.01 * t, 0.05, 0.03, 0.08) for t in range(4)]
    rows += [row("lam", "lam = 0", 0.4, 0.0, -0.01, 0.01), row("lam", "lam = 1", 0.45, 0.02, None, None)]
    fig = figures.fig_secondary_sweeps(rows, "m")
    try:
        axes = fig.get_axes()
        assert [_bands_surround_their_lines(a) for a in axes] == [1, 1]
        tau = axes[0]
        band = [c for c in tau.collections if c.get_label().endswith(figures.BAND_SUFFIX)][0]
        verts = np.concatenate([p.vertices for p in band.get_paths()])
        ev = np.array([r["final"]["m"] for r in rows[:4]])
        # the band is Algorithm 1 minus the interval's ends: it lies below Algorithm 1's line (ahead)
        for i, e in enumerate(ev):
            at = verts[np.isclose(verts[:, 0], i), 1]
            assert at.min() == pytest.approx(e - 0.08) and at.max() == pytest.approx(e - 0.03)
        legend = [t.get_text() for t in axes[0].get_legend().get_texts()]
        assert "random set, same size" + figures.BAND_SUFFIX in legend
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


# ----------------------------------------------------------------------------------------------
# a full output disk: results first and atomically, figures after; one line naming the file; no
# partial file; no results.json beside another run's files; folders shared between roles


@pytest.fixture
def filling_disk(monkeypatch):
    """``fill(folder, fails)``: files opened for writing under ``folder`` whose name ``fails(name)``
    accepts hit ENOSPC half-way through their first write (the bytes before it land, as on a
    real disk); every other file is written normally."""
    import builtins
    import errno

    real_open = builtins.open

    class Filling:
        def __init__(self, f):
            self._f = f

        def write(self, data):
            self._f.write(data[: len(data) // 2])
            self._f.flush()
            raise OSError(errno.ENOSPC, "No space left on device")

        def __getattr__(self, name):
            return getattr(self._f, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self._f.close()

    def fill(folder, fails):
        def fake_open(file, mode="r", *args, **kwargs):
            f = real_open(file, mode, *args, **kwargs)
            path = Path(os.fspath(file)) if isinstance(file, (str, os.PathLike)) else None
            if path is not None and any(c in mode for c in "wxa") and str(path).startswith(str(folder)) \
                    and fails(path.name):
                return Filling(f)
            return f

        monkeypatch.setattr(builtins, "open", fake_open)

    return fill


def _earlier_run(out: Path) -> dict[str, bytes]:
    """An earlier run's files in ``out``: its results.json lists its figures."""
    out.mkdir(parents=True)
    files = {"results.json": json.dumps({"command": "earlier", "figures": ["fig_old.png", "fig8_pr_curves.png"]}).encode(),
             "report.md": b"# earlier\n", "fig_old.png": b"old png", "fig8_pr_curves.png": b"old png 8"}
    for name, data in files.items():
        (out / name).write_bytes(data)
    return files


_TINY_RUN = ["reproduce", "--preset", "tiny", "--seeds", "1", "--no-secondary", "--no-progress",
             "--random-repeats", "2", "--max-random-repeats", "2"]


@pytest.mark.tiny_scenario
@pytest.mark.parametrize("full_from", ["results", "figures", "fig8"])
def test_a_full_output_disk_names_the_file_and_leaves_no_mixed_folder(full_from, request, tiny_cache, tmp_path,
                                                                      filling_disk, capsys, caplog):
    request.getfixturevalue("tiny_scenario")  # the scenario is in tiny_cache: the run only loads it
    out = tmp_path / "out"
    earlier = _earlier_run(out)
    if full_from == "results":  # nothing fits
        filling_disk(out, lambda name: True)
    elif full_from == "figures":  # results.json and report.md fit, the figures do not
        filling_disk(out, lambda name: ".png" in name)
    else:  # one figure does not fit (a file-size limit: the biggest), the others do
        filling_disk(out, lambda name: "fig8" in name)
    with caplog.at_level("WARNING"):
        rc = cli.main([*_TINY_RUN, "--out", str(out), "--cache-dir", str(tiny_cache)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1, err
    assert not [r for r in caplog.records if r.levelname in ("ERROR", "CRITICAL")], caplog.text
    files = {p.name: p.read_bytes() for p in out.iterdir()}
    assert not [n for n in files if n.startswith(".")], files.keys()  # no temporary left
    if full_from == "results":
        assert "No space left" in err[0] and str(out / "results.json") in err[0] and "nothing of this run" in err[0]
        assert files == earlier  # the earlier run is untouched
    else:  # results.json and report.md list only the figures written, and say which were not
        res, report = json.loads(files["results.json"]), files["report.md"].decode()
        missing = res["figures_not_written"]
        assert res["command"].startswith("selfhelp reproduce") and set(missing.values()) == {"No space left on device"}
        assert sorted(files) == sorted(["report.md", "results.json", *res["figures"]])  # no partial PNG, no earlier one
        if full_from == "figures":
            assert res["figures"] == [] and len(missing) >= 5 and "![" not in report
        else:
            assert list(missing) == ["fig8_pr_curves.png"] and len(res["figures"]) >= 4
            assert all(f"![{n}]({n})" in report for n in res["figures"]) and "![fig8" not in report
        assert all(f"- `{n}`: No space left" in report for n in missing)
        first = next(iter(missing))
        assert str(out / first) in err[0] and f"{len(missing)} figures not written" in err[0], err
        assert "list them as not written" in err[0], err


def test_reproduce_refuses_a_nearly_full_disk_before_any_work(tmp_path, capsys, monkeypatch):
    """The writability probe creates an empty file, which a full disk allows; the free space is checked too."""
    import shutil

    from selfhelp_env.scenario import Scenario

    monkeypatch.setattr(Scenario, "build", lambda *a, **k: pytest.fail("work started before the checks"))
    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(100 * 2**30, 100 * 2**30, 2**20))
    out = tmp_path / "out"
    assert cli.main([*_TINY_RUN, "--out", str(out), "--cache-dir", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out=" in err[0] and "1.0 MiB free" in err[0] and "16 MiB" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_topics_set_sharing_a_folder_is_said_in_results_and_report(tmp_path):
    from selfhelp_env.experiment import reproduce

    (tmp_path / "repo").mkdir()
    (tmp_path / "route").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "repo")
    folders = reproduce.check_folders({"repository": str(tmp_path / "repo"), "route": str(tmp_path / "route"),
                                       "topics_set": str(tmp_path / "link")})
    assert reproduce.shared_folders(folders) == [["repository", "topics_set"]]
    assert reproduce.shared_folders({"repository": str(tmp_path / "repo"), "route": str(tmp_path / "route")}) == []
    with pytest.raises(ValueError, match="^--route=.*same folder as --repository="):
        reproduce.check_folders({"repository": str(tmp_path / "repo"), "route": str(tmp_path / "link") + "/"})
