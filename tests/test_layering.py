"""The layer rule (DESIGN.md 1): imports go downward only; the device sees only rchal.spec (the
register map) and rchal.wire (the link's wire contract); the support package rcsdk (below
every layer, importable by each) imports none of them."""
import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
FORBIDDEN = {
    "rchal": ("rcapi", "rcddk", "rcdevice_sim"),
    "rcddk": ("rcapi", "rcdevice_sim"),
    "rcdevice_sim": ("rcapi", "rcddk"),
    "rcsdk": ("rcapi", "rcddk", "rchal", "rcdevice_sim", "rcstream"),
}
DEVICE_MAY_IMPORT = ("rchal.spec", "rchal.wire")


def imports(path: pathlib.Path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module


def test_no_upward_imports():
    bad = []
    for pkg, forbidden in FORBIDDEN.items():
        for path in (ROOT / pkg).rglob("*.py"):
            for line, mod in imports(path):
                top = mod.split(".")[0]
                if top in forbidden:
                    bad.append(f"{path.relative_to(ROOT)}:{line} imports {mod}")
                if pkg == "rcdevice_sim" and top == "rchal" and not mod.startswith(DEVICE_MAY_IMPORT):
                    bad.append(f"{path.relative_to(ROOT)}:{line} imports {mod} (only rchal.spec, rchal.wire)")
    assert not bad, "\n".join(bad)
