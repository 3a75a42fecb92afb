"""README and the docs pages: their generated tables agree with their sources (the preset table with
the configuration classes, docs/AGENTS.md's leaderboard with its comparison file), README holds
the two commands CI and users run, its quick start runs, the links between the pages resolve, and
every ``results/`` file the pages name exists."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the pages that are read by people: README, the notes, the contributing guide, docs/
PAGES = ("README.md", "NOTES.md", "CONTRIBUTING.md", *sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")))
MAIN_JOB = "bash scripts/setup.sh && .venv/bin/selfhelp reproduce --preset small --seed 0 --out results/small-seed0"
TEST_COMMAND = "bash scripts/setup.sh && .venv/bin/python -m pytest"

_TINY_COMPARISON = {
    "splits": {"heldout": [1000, 1001]}, "reset_seeds": [0], "command": "c",
    "by_split": {"heldout": {"agents": {"rebuild": {"iqm": 0.25, "iqm_ci_low": 0.1, "iqm_ci_high": 0.4,
                                                    "raw_return_per_step": 1.0, "raw_return_mean": 79.0}}}},
    "criteria": {"x": {"rule": "r", "by_split": {"heldout": False}, "holds": False}},
}


def _tables():
    spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "scripts" / "readme_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _text(page: str) -> str:
    return (ROOT / page).read_text()


def _fenced(text: str, lang: str) -> list[str]:
    """The bodies of the fenced code blocks of ``lang`` in a Markdown text."""
    return re.findall(rf"^```{lang}\n(.*?)^```", text, flags=re.M | re.S)


def _prose(text: str) -> str:
    """A Markdown text without its fenced code blocks."""
    return re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)


# ----------------------------------------------------------------------------------------------
# generated tables


def test_the_scripts_module_is_this_checkouts():
    assert Path(_tables().__file__).resolve() == ROOT / "scripts" / "readme_tables.py"


def test_readme_preset_table_matches_the_code():
    mod = _tables()
    text = _text("README.md")
    assert mod.splice(text, mod.table()) == text, "run: python scripts/readme_tables.py"


def test_agents_page_v3_leaderboard_matches_its_comparison_file():
    mod = _tables()
    text = _text("docs/AGENTS.md")
    assert mod.LB_BEGIN in text and mod.LB_END in text
    assert mod.render(text, "docs/AGENTS.md") == text, "run: python scripts/readme_tables.py"


def test_every_page_with_generated_tables_is_current():
    mod = _tables()
    assert set(mod.pages()) == {"README.md", "docs/AGENTS.md", "docs/RESULTS.md"}
    for page in mod.pages():
        assert mod.render(_text(page), page) == _text(page), f"{page}: run python scripts/readme_tables.py"
    assert mod.main(["--check"]) == 0


def test_the_check_fails_when_the_page_and_the_comparison_file_disagree(tmp_path, monkeypatch, capsys):
    mod = _tables()
    other = tmp_path / "compare.json"
    other.write_text(json.dumps(_TINY_COMPARISON))
    monkeypatch.setattr(mod, "LEADERBOARD_V3", other)
    text = _text("docs/AGENTS.md")
    new = mod.render(text, "docs/AGENTS.md")
    assert new != text and "| rebuild | 0.250 [0.100, 0.400] |" in new
    assert mod.main(["--check"]) == 1 and "docs/AGENTS.md" in capsys.readouterr().err
    assert _text("docs/AGENTS.md") == text  # --check writes nothing


def test_the_check_fails_when_the_size_sweep_and_its_results_file_disagree(tmp_path, monkeypatch, capsys):
    mod = _tables()
    result = json.loads(mod.SIZE_SWEEP_CITY.read_text())
    result["repository_size_sweep"]["sizes"][0]["budget"] = 999_999
    other = tmp_path / "results.json"
    other.write_text(json.dumps(result))
    monkeypatch.setattr(mod, "SIZE_SWEEP_CITY", other)
    text = _text("docs/RESULTS.md")
    assert "| 999,999 |" in mod.render(text, "docs/RESULTS.md") and "| 999,999 |" not in text
    assert mod.main(["--check"]) == 1 and "docs/RESULTS.md" in capsys.readouterr().err


def test_the_check_fails_when_the_preset_table_is_edited(monkeypatch):
    mod = _tables()
    text = _text("README.md").replace("| 320 x 240 |", "| 321 x 240 |", 1)
    assert mod.render(text, "README.md") != text


def test_render_refuses_a_page_without_tables_or_without_its_markers():
    mod = _tables()
    with pytest.raises(ValueError, match="holds no generated table"):
        mod.render("text", "NOTES.md")
    with pytest.raises(ValueError, match="no <!-- leaderboard-v3:begin -->"):
        mod.render("no markers here", "docs/AGENTS.md")


def test_leaderboard_follows_its_file():
    mod = _tables()
    out = mod.leaderboard(json.loads(json.dumps(_TINY_COMPARISON)))
    assert "| rebuild | 0.250 [0.100, 0.400] | 1.00 | 79.0 | — | — |" in out and "| x | r | False | False |" in out


def test_table_follows_a_config_change(monkeypatch):
    mod = _tables()
    from selfhelp_env.topics import config as tc

    before = mod.table()
    monkeypatch.setitem(tc.PRESETS, "small", {**tc.PRESETS["small"], "n_topics": 7})
    assert mod.table() != before


def test_every_stage_config_defaults_to_the_small_preset():
    """README says every config's defaults equal the small preset."""
    from selfhelp_env.evolution import EvolutionConfig
    from selfhelp_env.fabmap import FabmapConfig
    from selfhelp_env.topics import TopicConfig
    from selfhelp_env.vision import VisionConfig
    from selfhelp_env.world import WorldConfig

    for cls in (WorldConfig, VisionConfig, TopicConfig, FabmapConfig, EvolutionConfig):
        assert cls() == cls.from_preset("small"), cls.__name__


# ----------------------------------------------------------------------------------------------
# README's commands and quick start


def test_readme_holds_the_two_commands_verbatim_in_bash_blocks():
    lines = [ln.strip() for block in _fenced(_text("README.md"), "bash") for ln in block.splitlines()]
    assert MAIN_JOB in lines
    assert TEST_COMMAND in lines


def test_ci_runs_the_readme_test_command():
    """.ci/run installs with scripts/setup.sh and then runs README's test command's pytest."""
    setup, pytest_cmd = TEST_COMMAND.split(" && ")
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines() if not ln.lstrip().startswith("#")]
    assert setup in ci
    assert any(ln.endswith(pytest_cmd) for ln in ci), "the last step of .ci/run is README's pytest"


def test_readme_quick_start_runs_without_a_cache():
    (block,) = [b for b in _fenced(_text("README.md"), "python") if 'source="synthetic"' in b]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, "README.md quick start", "exec"), {})
    assert re.fullmatch(r"return -?[\d.]+, journey tolerant AP [\d.]+\n", out.getvalue()), out.getvalue()


# ----------------------------------------------------------------------------------------------
# links and results files


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[`*_]|\[([^]]*)\]\([^)]*\)", lambda m: m.group(1) or "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    for line in _prose(page.read_text()).splitlines():
        m = re.match(r"#{1,6} (.+)", line)
        if m:
            slug = _slug(m.group(1))
            n = seen.get(slug, 0)
            seen[slug] = n + 1
    out = set()
    for slug, n in seen.items():
        out |= {slug, *(f"{slug}-{i}" for i in range(1, n))}
    return out


def test_slug_follows_github():
    assert _slug("The earlier environment: `SelfHelp/SamplingSet-v1` (world-v4 pools)") == \
        "the-earlier-environment-selfhelpsamplingset-v1-world-v4-pools"
    assert _slug("Retrieval, calibrated without looking at precision") == "retrieval-calibrated-without-looking-at-precision"


@pytest.mark.parametrize("page", PAGES)
def test_links_between_the_pages_resolve(page):
    bad = []
    for target in re.findall(r"\]\(([^)\s]+)\)", _prose(_text(page))):
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        dest = (ROOT / page).parent / path if path else ROOT / page
        if not dest.exists():
            bad.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            bad.append(f"{target}: no heading with that anchor")
    assert not bad, f"{page}: {bad}"


def test_every_results_file_the_pages_name_exists():
    """Every ``results/...`` path in README, NOTES, CONTRIBUTING and docs/ exists, unless it is a
    command's output (below an ``--out`` the pages name, e.g. a job not run yet) or a pattern."""
    texts = {page: _text(page) for page in PAGES}
    outs = {m.rstrip("/") for t in texts.values() for m in re.findall(r"--out\s+(results/[\w./-]+)", t)}
    missing = []
    for page, text in texts.items():
        for path in re.findall(r"results/[\w./*-]+", text):
            path = path.rstrip(".")
            if any(ch in path for ch in "*") or "NAME" in path or path.endswith("/"):
                continue
            if (ROOT / path).exists() or any(path == o or path.startswith(o + "/") for o in outs):
                continue
            missing.append(f"{page}: {path}")
    assert not missing, missing
