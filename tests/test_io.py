"""selfhelp_env._io: every JSON, text and image file the package writes goes through it."""

from __future__ import annotations

from pathlib import Path

# ----------------------------------------------------------------------------------------------
# every JSON, text and image file the package writes goes through _io (atomic, strict JSON)

#: modules with a write of their own: the cache (its own commit protocol), _io itself, and a
#: module whose record is still written with Path.write_text (to move to _io.write_json_atomic)
_OWN_WRITES = {"selfhelp_env/_io.py", "selfhelp_env/cache.py"}


def test_package_files_are_written_through_io():
    import ast

    root = Path(__file__).resolve().parents[1]
    found = []
    for path in sorted((root / "selfhelp_env").rglob("*.py")):
        rel = str(path.relative_to(root))
        if rel in _OWN_WRITES:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                f = node.func
                direct = f.attr in ("write_text", "write_bytes", "imwrite")
                dump = f.attr == "dump" and isinstance(f.value, ast.Name) and f.value.id == "json"
                figure = f.attr == "savefig" and not (  # drawing into an in-memory buffer is not a write
                    node.args and isinstance(node.args[0], ast.Name) and node.args[0].id == "buf")
                if direct or dump or figure:
                    found.append(f"{rel}:{node.lineno} {f.attr}")
    assert not found, "writes that bypass selfhelp_env._io: " + ", ".join(found)
