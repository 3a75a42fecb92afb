"""The observation probe of SamplingSet-v3: its statistics on constructed episodes (a feature that
decides the label scores AUC 1 and beats progress; a label unrelated to it scores near 0.5), and
the whole measurement on synthetic tiny journeys."""

from __future__ import annotations

import numpy as np
import pytest

from selfhelp_env.agents import probe_v3


def _episodes(n_journeys, rng, informative=True):
    eps = []
    for _ in range(n_journeys):
        y = rng.random(40) < 0.2
        y[0] = True
        signal = y.astype(float) if informative else rng.random(40)
        x = np.column_stack([signal + 0.1 * rng.normal(size=40), rng.normal(size=40)])
        eps.append({"x": x, "progress": np.linspace(0, 1, 40)[:, None], "new_kind": y, "boundary": y})
    return eps


def test_probe_statistics_tell_an_informative_feature_from_none():
    rng = np.random.default_rng(0)
    fit = _episodes(8, rng)
    models = {f: probe_v3._fit(fit, f, "new_kind") for f in ("x", "progress")}
    good = probe_v3.split_scores(models, _episodes(10, rng), "new_kind", reps=300)
    assert good["auc_observation"] > 0.99 and good["auc_observation_ci"][0] > probe_v3.USABLE_AUC
    assert good["auc_difference"] > 0.3 and good["auc_difference_ci"][0] > 0
    fit = _episodes(8, rng, informative=False)
    models = {f: probe_v3._fit(fit, f, "new_kind") for f in ("x", "progress")}
    none = probe_v3.split_scores(models, _episodes(10, rng, informative=False), "new_kind", reps=300)
    assert abs(none["auc_observation"] - 0.5) < 0.15 and none["auc_observation_ci"][0] < probe_v3.USABLE_AUC
    with pytest.raises(ValueError, match="one value only"):
        probe_v3._fit([{**fit[0], "new_kind": np.zeros(40, bool)}], "x", "new_kind")


def test_probe_measures_synthetic_journeys_and_refuses_held_out_training():
    res = probe_v3.measure({"preset": "tiny", "source": "synthetic"}, {"heldout": [1000, 1001]}, train="0-2",
                           reps=200)
    s = res["by_split"]["heldout"]
    for label in probe_v3.LABELS:
        d = s[label]
        assert 0 <= d["auc_observation"] <= 1 and d["steps"] > 0
        lo, hi = d["auc_difference_ci"]
        assert lo <= d["auc_difference"] + 1e-9 and d["auc_difference"] <= hi + 1e-9
    assert set(res["criteria"]) == set(probe_v3.CRITERIA) and res["train_seeds"] == [0, 1, 2]
    with pytest.raises(ValueError, match="at least 2 journeys"):
        probe_v3.measure({"preset": "tiny", "source": "synthetic"}, {"heldout": [1000]}, train="0-2")
    with pytest.raises(ValueError, match="outside the training split"):
        probe_v3.measure({"preset": "tiny", "source": "synthetic"}, {"heldout": [1000]}, train="1000")
