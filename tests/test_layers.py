"""The package's layers (docs/architecture.md): every module belongs to one, and no import goes
up a layer. Read from the source (every ``import``, at the top or inside a function), so a lazy
import counts as much as any other."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "evcli"

# top to bottom: a module may import its own layer and the layers below it, never one above
LAYERS = [
    ("faces", {"evcli", "evcli.__main__", "evcli.cli", "evcli.cli_reference", "evcli.api"}),
    ("outputs", {"evcli.outputs"}),
    ("studies", {"evcli.studies"}),
    ("engine", {"evcli.engine", "evcli.physics", "evcli.control"}),
    ("inputs", {"evcli.inputs"}),
    ("base", {"evcli.errors", "evcli.units", "evcli.interrupts", "evcli.smoothing"}),
]


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(module: str) -> int:
    """The index in LAYERS of the layer that holds ``module`` (its longest matching prefix)."""
    best = None
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > best[1]):
                best = (index, len(prefix))
    assert best is not None, f"{module} is in no layer"
    return best[0]


def _imports(path: Path) -> set[str]:
    """The evcli modules ``path`` imports (``from evcli import x`` names the module evcli.x where
    that is a module, else the package, the faces' layer; ``__version__`` is left out)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.split(".")[0] == "evcli"}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "evcli":
            for alias in node.names:
                if (node.module, alias.name) == ("evcli", "__version__"):  # a number every layer may print
                    continue
                candidate = f"{node.module}.{alias.name}"
                is_module = (PACKAGE.parent / (candidate.replace(".", "/") + ".py")).exists() or (
                    PACKAGE.parent / candidate.replace(".", "/")
                ).is_dir()
                found.add(candidate if is_module else node.module)
    return found


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def test_every_module_is_in_a_layer():
    for module in _modules():
        _layer(module)


def test_no_module_sits_loose_at_the_top():
    """The top of the package holds the faces and the base only; everything else is in a layer's
    folder."""
    loose = {p.stem for p in PACKAGE.glob("*.py")} - {
        "__init__",
        "__main__",
        "cli",
        "cli_reference",  # docs/cli.md's synopsis, written from the CLI (a face's own page)
        "api",
        "errors",
        "units",
        "interrupts",
        "smoothing",
    }
    assert loose == set()


def _upward_imports(module: str, path: Path) -> list[str]:
    """The imports of ``module`` (its source at ``path``) that go up a layer."""
    mine = _layer(module)
    return [
        f"{module} ({LAYERS[mine][0]}) imports {imported} ({LAYERS[_layer(imported)][0]})"
        for imported in sorted(_imports(path))
        if _layer(imported) < mine
    ]


def test_no_import_goes_up_a_layer():
    assert [line for module, path in _modules().items() for line in _upward_imports(module, path)] == []


def test_the_checker_sees_an_upward_import(tmp_path):
    """The rule catches what it is for: an engine module importing a study (lazily, inside a
    function) or the package's own face (``from evcli import main``) is reported; the version
    number is not a face."""
    source = tmp_path / "bad.py"
    source.write_text(
        "from evcli import __version__\n"
        "def f():\n    from evcli.studies.run import run_vehicle\n"
        "def g():\n    from evcli import main\n"
    )
    assert _upward_imports("evcli.engine.bad", source) == [
        "evcli.engine.bad (engine) imports evcli (faces)",
        "evcli.engine.bad (engine) imports evcli.studies.run (studies)",
    ]
