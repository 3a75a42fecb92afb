"""The package's layering, as docs/DESIGN.md draws it.

- Import direction: every import of every module under ``selfhelp_env/`` (at the top of a module
  and inside functions, read from the source) goes from a layer to a lower one, with the layers
  of DESIGN.md's ``layers`` block.
- Every module under ``selfhelp_env/`` is named in DESIGN.md.
- Only command modules (``cli.py``, ``*/cli.py``, ``agents/_cli.py``, modules with
  ``add_arguments`` and ``run``) import argparse or define ``main``.
- The lower stages do not pull in the heavy libraries of the stages above them. Each import runs
  in a fresh interpreter, and the test inspects ``sys.modules`` afterwards, so what an earlier
  test imported cannot hide a leak.

The checks are functions of given data (module sources, import lists, DESIGN.md's text), so the
tests below also show each one failing on a planted violation.
"""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "selfhelp_env"
DESIGN = ROOT / "docs" / "DESIGN.md"

# ----------------------------------------------------------------------------------------------
# import direction and module names (read from the sources and DESIGN.md)


def package_modules(package: Path) -> dict[str, Path]:
    """Dotted name -> file of every module under ``package`` (a package is its ``__init__.py``)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def module_imports(source: str, module: str, is_package: bool, known: Iterable[str]) -> list[str]:
    """The absolute names ``module`` imports anywhere in ``source`` (relative imports resolved;
    ``from X import Y`` is ``X.Y`` when that is one of the ``known`` modules, else ``X``)."""
    known = set(known)
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = module.split(".") if is_package else module.split(".")[:-1]
                parent = parent[: len(parent) - node.level + 1]
                base = ".".join(parent + ([node.module] if node.module else []))
            out += [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
    return out


def import_edges(package: Path) -> list[tuple[str, str]]:
    """``(importer, imported)`` for every import of a module of ``package`` by one of its modules."""
    modules = package_modules(package)
    top = package.name
    edges = []
    for name, path in modules.items():
        for target in module_imports(path.read_text(), name, path.name == "__init__.py", modules):
            if target == top or target.startswith(top + "."):
                edges.append((name, target))
    return edges


def parse_layers(design: str) -> list[list[str]]:
    """The layers of DESIGN.md's fenced ``layers`` block, bottom first (``#`` starts a comment)."""
    found = re.findall(r"^```layers\n(.*?)^```", design, flags=re.S | re.M)
    if len(found) != 1:
        raise ValueError(f"DESIGN.md must hold exactly one ```layers block; found {len(found)}")
    layers = [line.split("#")[0].split() for line in found[0].splitlines()]
    return [layer for layer in layers if layer]


def unit_of(module: str) -> str:
    """The layered unit of a module: the package or top-level module under the root, or the root."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def layering_violations(edges: Iterable[tuple[str, str]], layers: list[list[str]]) -> list[str]:
    """Every import that does not go down the ``layers`` (imports within one unit are free)."""
    rank = {unit: i for i, layer in enumerate(layers) for unit in layer}
    bad = []
    for importer, imported in edges:
        a, b = unit_of(importer), unit_of(imported)
        if a == b:
            continue
        missing = [u for u in (a, b) if u not in rank]
        if missing:
            bad.append(f"{importer} -> {imported}: {', '.join(missing)} is in no layer of DESIGN.md")
        elif rank[b] >= rank[a]:
            where = "the same layer" if rank[b] == rank[a] else "a higher layer"
            bad.append(f"{importer} -> {imported}: {b} is in {where} than {a} (layer {rank[a]}: {' '.join(layers[rank[a]])})")
    return bad


def unnamed_modules(files: Iterable[str], design: str) -> list[str]:
    """The module files (paths relative to the package) that ``design`` does not name in backticks
    (a package's ``__init__.py`` is named by its folder, ``world/``)."""
    out = []
    for rel in files:
        names = [rel]
        if rel.endswith("__init__.py") and rel != "__init__.py":
            names.append(rel[: -len("__init__.py")])
        if not any(re.search(rf"`(selfhelp_env/)?{re.escape(n)}`", design) for n in names):
            out.append(rel)
    return out


def test_imports_go_down_the_layers_of_design_md():
    layers = parse_layers(DESIGN.read_text())
    edges = import_edges(PACKAGE)
    assert len(edges) > 200  # the sources were read (module-level and in-function imports)
    assert layering_violations(edges, layers) == []


def test_every_module_is_named_in_design_md():
    files = [str(p.relative_to(PACKAGE)) for p in sorted(PACKAGE.rglob("*.py"))]
    assert unnamed_modules(files, DESIGN.read_text()) == []


def test_the_layering_check_fails_on_an_upward_or_sideways_import(tmp_path):
    """A synthetic package: an env module importing an agent inside a function, and one stage
    importing its sibling of the same layer, are both reported; a downward import is not."""
    pkg = tmp_path / "selfhelp_env"
    for sub in ("envs", "agents", "topics", "fabmap"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "envs" / "budget.py").write_text("def main():\n    from selfhelp_env.agents.policies import PaperPolicy\n")
    (pkg / "agents" / "policies.py").write_text("from ..envs import budget\nimport selfhelp_env.topics\n")
    (pkg / "topics" / "novelty.py").write_text("from selfhelp_env import fabmap\n")
    layers = parse_layers("```layers\nselfhelp_env\ntopics fabmap  # siblings\nenvs\nagents\n```\n")
    bad = layering_violations(import_edges(pkg), layers)
    assert len(bad) == 2, bad
    assert bad[0].startswith("selfhelp_env.envs.budget -> selfhelp_env.agents.policies: agents is in a higher layer")
    assert bad[1].startswith("selfhelp_env.topics.novelty -> selfhelp_env.fabmap: fabmap is in the same layer")
    # a unit DESIGN.md does not place is reported too
    assert "sweep is in no layer" in layering_violations([("selfhelp_env.sweep", "selfhelp_env.envs")], layers)[0]
    with pytest.raises(ValueError, match="exactly one"):
        parse_layers("no block here")


def test_the_module_name_check_fails_on_an_unnamed_module():
    design = "`world/` holds `world/config.py`; the root is `__init__.py` and `selfhelp_env/cache.py`."
    assert unnamed_modules(["__init__.py", "cache.py", "world/__init__.py", "world/config.py"], design) == []
    assert unnamed_modules(["world/towns.py", "envs/__init__.py", "config.py"], design) == [
        "world/towns.py", "envs/__init__.py", "config.py"]


def non_command_parsers(source: str, rel: str) -> list[str]:
    """What makes module ``rel`` (path under the package) a library module with command-line code:
    an ``argparse`` import or a ``main`` function, unless it is a command module (``cli.py``,
    ``*/cli.py``, ``agents/_cli.py``, or a module with ``add_arguments`` and ``run``)."""
    tree = ast.parse(source)
    functions = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
    if Path(rel).name in ("cli.py", "_cli.py") or {"add_arguments", "run"} <= functions:
        return []
    found = ["def main"] if "main" in functions else []
    if any(isinstance(n, ast.Import) and any(a.name == "argparse" for a in n.names)
           or isinstance(n, ast.ImportFrom) and n.module == "argparse" for n in ast.walk(tree)):
        found.append("import argparse")
    return found


def test_only_command_modules_parse_arguments():
    bad = {str(p.relative_to(PACKAGE)): non_command_parsers(p.read_text(), str(p.relative_to(PACKAGE)))
           for p in sorted(PACKAGE.rglob("*.py"))}
    assert {k: v for k, v in bad.items() if v} == {}


def test_the_command_module_check_fails_on_a_main_in_a_library_module():
    library = "import argparse\n\ndef measure():\n    pass\n\ndef main(argv=None):\n    argparse.ArgumentParser()\n"
    assert non_command_parsers(library, "envs/budget.py") == ["def main", "import argparse"]
    command = library + "\ndef add_arguments(parser):\n    pass\n\ndef run(args):\n    return 0\n"
    assert non_command_parsers(command, "agents/budget.py") == []
    assert non_command_parsers(library, "vision/cli.py") == []


# ----------------------------------------------------------------------------------------------
# heavy libraries stay out of the light modules

HEAVY = ("mujoco", "cv2", "faiss", "torch")

# module -> heavy libraries it must NOT import
RULES = {
    "selfhelp_env.topics": HEAVY,
    "selfhelp_env.fabmap": HEAVY,
    "selfhelp_env.vision": ("mujoco",),
    # the package root registers the environments with string entry points only
    "selfhelp_env": HEAVY,
    # an argument error in the CLI must not pay for any stage's start-up
    "selfhelp_env.cli": HEAVY,
}


def _imported(module: str, watch: tuple[str, ...]) -> list[str]:
    code = (
        "import json, sys\n"
        f"import {module}\n"
        f"print(json.dumps([m for m in {list(watch)!r} if m in sys.modules]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("module", sorted(RULES))
def test_stage_import_does_not_pull_heavy_libraries(module):
    leaked = _imported(module, RULES[module])
    assert leaked == [], f"import {module} imports {leaked}; make those imports lazy (inside the functions that need them)"


def test_the_guard_can_fail():
    """The probe itself sees a heavy import (cv2 is what vision's feature extraction uses)."""
    assert _imported("cv2", ("cv2",)) == ["cv2"]


def test_cli_help_imports_no_stage():
    """``selfhelp --help`` lists the commands without importing any of their modules."""
    code = (
        "import json, sys, contextlib, io\n"
        "from selfhelp_env import cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        cli.main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "mods = [m for m, _ in cli.COMMANDS.values()]\n"
        f"print(json.dumps(sorted([m for m in mods + {list(HEAVY)!r} if m in sys.modules])))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
