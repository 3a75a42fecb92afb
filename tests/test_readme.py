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
