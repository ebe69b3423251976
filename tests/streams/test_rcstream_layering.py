"""rcstream imports only rchal (and numpy, zstandard, Pillow and the standard library)."""
import ast
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
ALLOWED = {"rchal", "numpy", "zstandard", "PIL"}


def test_rcstream_imports_only_rchal():
    bad = []
    for path in (ROOT / "rcstream").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 else []
            for mod in names:
                top = mod.split(".")[0]
                if top not in ALLOWED and top not in sys.stdlib_module_names:
                    bad.append(f"{path.relative_to(ROOT)} imports {mod}")
    assert not bad, "\n".join(bad)
