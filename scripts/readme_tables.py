"""Generate README's preset table from the configuration classes (the one source of the sizes).

    python scripts/readme_tables.py          # rewrite the table between the README markers
    python scripts/readme_tables.py --check  # exit 1 if README's table differs from the code

The table sits between ``<!-- presets:begin -->`` and ``<!-- presets:end -->`` in README.md;
tests/test_readme.py runs the check, so a preset change that is not regenerated fails the suite.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- presets:begin -->", "<!-- presets:end -->"


def _configs(preset: str) -> dict:
    from selfhelp_env.scenario import ScenarioConfig

    from selfhelp_env.envs.journey_env import BUDGETS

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


def splice(text: str, new_table: str) -> str:
    if BEGIN not in text or END not in text:
        raise ValueError(f"README.md has no {BEGIN} ... {END} markers")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{new_table}\n{END}{tail}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if README.md's table differs from the code")
    args = ap.parse_args(argv)
    readme = ROOT / "README.md"
    text = readme.read_text()
    new = splice(text, table())
    if args.check:
        if new != text:
            print("README.md's preset table differs from the code; run python scripts/readme_tables.py", file=sys.stderr)
            return 1
        return 0
    readme.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
