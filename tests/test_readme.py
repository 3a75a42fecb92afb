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
