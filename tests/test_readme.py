"""README's preset table is generated from the configuration classes and must agree with them."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tables():
    spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "scripts" / "readme_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_readme_preset_table_matches_the_code():
    mod = _tables()
    text = (ROOT / "README.md").read_text()
    assert mod.splice(text, mod.table()) == text, "run: python scripts/readme_tables.py"


def test_readme_v3_leaderboard_matches_its_comparison_file():
    mod = _tables()
    text = (ROOT / "README.md").read_text()
    assert mod.render(text) == text, "run: python scripts/readme_tables.py"


def test_leaderboard_follows_its_file():
    import json

    mod = _tables()
    tiny = {"splits": {"heldout": [1000, 1001]}, "reset_seeds": [0], "command": "c",
            "by_split": {"heldout": {"agents": {"rebuild": {"iqm": 0.25, "iqm_ci_low": 0.1, "iqm_ci_high": 0.4,
                                                            "raw_return_per_step": 1.0, "raw_return_mean": 79.0}}}},
            "criteria": {"x": {"rule": "r", "by_split": {"heldout": False}, "holds": False}}}
    out = mod.leaderboard(json.loads(json.dumps(tiny)))
    assert "| rebuild | 0.250 [0.100, 0.400] | 1.00 | 79.0 | — | — |" in out and "| x | r | False | False |" in out


def test_table_follows_a_config_change(monkeypatch):
    mod = _tables()
    from selfhelp_env.topics import config as tc

    before = mod.table()
    monkeypatch.setitem(tc.PRESETS, "small", {**tc.PRESETS["small"], "n_topics": 7})
    assert mod.table() != before


def test_every_stage_config_defaults_to_the_small_preset():
    """README says every config's defaults equal the small preset (issue 13.2)."""
    from selfhelp_env.evolution import EvolutionConfig
    from selfhelp_env.fabmap import FabmapConfig
    from selfhelp_env.topics import TopicConfig
    from selfhelp_env.vision import VisionConfig
    from selfhelp_env.world import WorldConfig

    for cls in (WorldConfig, VisionConfig, TopicConfig, FabmapConfig, EvolutionConfig):
        assert cls() == cls.from_preset("small"), cls.__name__
