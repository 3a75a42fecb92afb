"""Generate the tables of README and the docs pages: the presets (README) from the configuration
classes (the one source of the sizes) and the SamplingSet-v3 leaderboard (docs/AGENTS.md) from its
comparison file.

    python scripts/readme_tables.py          # rewrite the tables between the markers of every page
    python scripts/readme_tables.py --check  # exit 1 if a page's table differs from its source

The preset table sits in README.md between ``<!-- presets:begin -->`` and ``<!-- presets:end -->``,
the leaderboard in docs/AGENTS.md between ``<!-- leaderboard-v3:begin -->`` and
``<!-- leaderboard-v3:end -->`` (from :data:`LEADERBOARD_V3`), the city's repository-size sweep in
docs/RESULTS.md (from :data:`SIZE_SWEEP_CITY`); :data:`TABLES` lists every generated
table with its page. tests/test_readme.py runs the check, so a change that is not regenerated
fails the suite.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- presets:begin -->", "<!-- presets:end -->"
LB_BEGIN, LB_END = "<!-- leaderboard-v3:begin -->", "<!-- leaderboard-v3:end -->"
#: the comparison that docs/AGENTS.md's SamplingSet-v3 leaderboard is generated from
LEADERBOARD_V3 = ROOT / "results" / "agents" / "compare_v3_small" / "compare.json"
SWEEP_BEGIN, SWEEP_END = "<!-- size-sweep-city:begin -->", "<!-- size-sweep-city:end -->"
#: the experiment that docs/RESULTS.md's repository-size sweep is generated from
SIZE_SWEEP_CITY = ROOT / "results" / "city_v3" / "results.json"


def _configs(preset: str) -> dict:
    from selfhelp_env.envs.journey_env import BUDGETS
    from selfhelp_env.scenario import ScenarioConfig

    c = ScenarioConfig.from_preset(preset)
    return {"world": c.world, "vision": c.vision, "topics": c.topics, "fabmap": c.fabmap, "evolution": c.evolution,
            "budget": BUDGETS["recurring"]["scenario"][preset]}


def _fmt(x) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return f"{x:,}"
    if isinstance(x, float):
        return f"{x:g}"
    return str(x)


#: (label, function of the preset's configs -> cell text)
ROWS = (
    ("image size (W x H)", lambda c: f"{c['world'].width} x {c['world'].height}"),
    ("repository (urban) / college / route images",
     lambda c: f"{_fmt(c['world'].n_urban)} / {_fmt(c['world'].n_college)} / {_fmt(c['world'].n_citycentre)}"),
    ("route sections / district kinds per journey / images per repository shard",
     lambda c: f"{_fmt(c['world'].n_sections)} / {_fmt(c['world'].journey_kinds)} / {_fmt(c['world'].shard_size)}"),
    ("route frame spacing / strict gt radius / tolerant gt radius (m)",
     lambda c: f"{_fmt(c['world'].route_spacing)} / {_fmt(c['world'].gt_radius)} / {_fmt(c['world'].gt_tolerance_radius)}"),
    ("vocabulary (words) / max keypoints", lambda c: f"{_fmt(c['vision'].vocab_size)} / {_fmt(c['vision'].max_keypoints)}"),
    ("LDA topics / Gibbs sweeps / fold-in sweeps / sampler partitions",
     lambda c: f"{c['topics'].n_topics} / {c['topics'].n_iter} / {c['topics'].fold_in_iter} / {c['topics'].partitions}"),
    ("retrieval smoothing lambda / mu", lambda c: f"{_fmt(c['topics'].lam)} / {_fmt(c['topics'].mu)}"),
    ("per cycle: most novel k / samples n / cycles",
     lambda c: f"{c['evolution'].k_novel} / {c['evolution'].n_samples} / {c['evolution'].n_cycles}"),
    ("retrieval exponent tau (weight P(d_q \\| d_j)^(tau / N_q))",
     lambda c: (f"{_fmt(c['evolution'].temperature)} N_q" if c["evolution"].length_scaled
                else _fmt(c["evolution"].temperature))),
    ("detector p(z=1 given e=1) / p(z=1 given e=0)",
     lambda c: f"{_fmt(c['fabmap'].p_z_given_e)} / {_fmt(c['fabmap'].p_z_given_not_e)}"),
    ("FAB-MAP exclude window (frames)", lambda c: _fmt(c["fabmap"].exclude_window)),
    ("SamplingSet-v2 on-board budget B (images, measured by its rule)", lambda c: _fmt(c["budget"])),
)


def table() -> str:
    from selfhelp_env._config import PRESET_NAMES

    presets = PRESET_NAMES
    cfgs = {p: _configs(p) for p in presets}
    lines = ["| setting | " + " | ".join(presets) + " |", "| --- | " + " | ".join("---" for _ in presets) + " |"]
    for label, fn in ROWS:
        lines.append(f"| {label} | " + " | ".join(fn(cfgs[p]) for p in presets) + " |")
    return "\n".join(lines)


def _iv(d: dict, key: str, fmt: str = ".3f") -> str:
    lo, hi = d.get(f"{key}_ci_low"), d.get(f"{key}_ci_high")
    if d.get(key) is None:
        return "—"
    return f"{d[key]:{fmt}}" + ("" if lo is None else f" [{lo:{fmt}}, {hi:{fmt}}]")


def leaderboard(result: dict) -> str:
    """The leaderboard of a comparison file: per split, every agent's IQM of the normalised score
    (0 = random, 1 = reference), raw return in AP points per step and per episode, and its
    probabilities of improvement over the best schedule and the rebuild rule, with 95 % intervals;
    then the criteria with their verdicts per split."""
    lines = [f"Journeys: {', '.join(f'{k} {v[0]}-{v[-1]} ({len(v)})' for k, v in result['splits'].items())}; "
             f"{len(result['reset_seeds'])} episodes per journey; the command: `{result.get('command', '')}`.", ""]
    for split, stats in result["by_split"].items():
        lines += [f"**{split}**", "",
                  "| agent | IQM (0 = random, 1 = reference) | AP points per step | return per episode | "
                  "P(X > best schedule) | P(X > rebuild) |", "| --- | --- | --- | --- | --- | --- |"]
        for name, d in stats["agents"].items():
            lines.append(f"| {name} | {_iv(d, 'iqm')} | {_iv(d, 'raw_return_per_step', '.2f')} | "
                         f"{d['raw_return_mean']:.1f} | {_iv(d, 'prob_improvement_vs_best_schedule', '.2f')} | "
                         f"{_iv(d, 'prob_improvement_vs_rebuild', '.2f')} |")
        lines.append("")
    splits = list(result["by_split"])
    lines += ["| criterion | rule | " + " | ".join(splits) + " | holds |", "| --- | --- | " + " | ".join("---" for _ in splits) + " | --- |"]
    for key, c in result["criteria"].items():
        per = " | ".join(str(c["by_split"].get(s_, "—")) for s_ in splits)
        lines.append(f"| {key} | {c['rule']} | {per} | {c.get('holds', '—')} |")
    return "\n".join(lines)


def leaderboard_table() -> str:
    import json

    if not LEADERBOARD_V3.is_file():
        return f"Not run yet: `{LEADERBOARD_V3.relative_to(ROOT)}` does not exist."
    return leaderboard(json.loads(LEADERBOARD_V3.read_text()))


def size_sweep_city_table() -> str:
    import json

    from selfhelp_env.experiment.report import size_sweep_table

    if not SIZE_SWEEP_CITY.is_file():
        return f"Not run yet: `{SIZE_SWEEP_CITY.relative_to(ROOT)}` does not exist."
    result = json.loads(SIZE_SWEEP_CITY.read_text())
    if "repository_size_sweep" not in result:
        return f"Not run yet: `{SIZE_SWEEP_CITY.relative_to(ROOT)}` has no repository-size sweep."
    return "\n".join([f"`{result['command']}`:", "", *size_sweep_table(result["repository_size_sweep"])])


def splice(text: str, new_table: str, begin: str = BEGIN, end: str = END) -> str:
    if begin not in text or end not in text:
        raise ValueError(f"the page has no {begin} ... {end} markers")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{new_table}\n{end}{tail}"


#: every generated table: (page relative to the root, begin marker, end marker, its generator)
TABLES = (
    ("README.md", BEGIN, END, table),
    ("docs/AGENTS.md", LB_BEGIN, LB_END, leaderboard_table),
    ("docs/RESULTS.md", SWEEP_BEGIN, SWEEP_END, size_sweep_city_table),
)


def pages() -> tuple[str, ...]:
    """The pages that hold generated tables, relative to the repository root."""
    return tuple(dict.fromkeys(page for page, *_ in TABLES))


def render(text: str, page: str = "README.md") -> str:
    """``page``'s text with every generated table of that page regenerated (its markers must be
    there)."""
    if page not in pages():
        raise ValueError(f"page={page!r} holds no generated table; pages: {', '.join(pages())}")
    for name, begin, end, fn in TABLES:
        if name == page:
            text = splice(text, fn(), begin, end)
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if a page's table differs from its source")
    args = ap.parse_args(argv)
    differ = []
    for page in pages():
        path = ROOT / page
        text = path.read_text()
        new = render(text, page)
        if new != text:
            differ.append(page)
            if not args.check:
                path.write_text(new)
    if args.check and differ:
        print(f"a table of {', '.join(differ)} differs from its source; run python scripts/readme_tables.py",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
