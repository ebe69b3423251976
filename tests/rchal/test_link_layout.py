"""Where the link's parts live (DESIGN.md 1): the wire contract in rchal.wire imports nothing
of ours outside itself, so the device end can share it; the register map does not reach the
link; the host end does not reach the device end."""
import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _modules(path: pathlib.Path, package: str):
    """Absolute names of the modules ``path`` (in ``package``) imports, relative ones resolved."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield node.lineno, [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                yield node.lineno, [".".join(base + ([node.module] if node.module else []))]
            elif node.module:
                yield node.lineno, [node.module]


def _bad(folder: str, allowed_prefix: str | tuple[str, ...], ours=("rchal", "rcddk", "rcapi", "rcdevice_sim")):
    bad = []
    for path in (ROOT / folder).rglob("*.py"):
        package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
        for line, names in _modules(path, package):
            for name in names:
                if name.split(".")[0] in ours and not name.startswith(allowed_prefix):
                    bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    return bad


def test_the_wire_contract_stands_on_its_own() -> None:
    assert not _bad("rchal/wire", "rchal.wire")


def test_the_register_map_knows_no_link() -> None:
    assert not _bad("rchal/spec", "rchal.spec")


def test_the_device_server_sees_only_the_datasheet_and_the_wire_contract() -> None:
    bad = [b for b in _bad("rcdevice_sim/serve", ("rchal.spec", "rchal.wire")) if "imports rcdevice_sim" not in b]
    assert not bad


def test_the_host_end_never_imports_the_device() -> None:
    assert not [b for b in _bad("rchal", "rchal") if "rcdevice_sim" in b]
