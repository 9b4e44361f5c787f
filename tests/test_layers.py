"""The package's layers (README, "What is inside"): each module imports only modules of its
own layer or of the layers before it, so the dependencies read top to bottom."""

import ast
from pathlib import Path

import ascent_opt

PKG = Path(ascent_opt.__file__).parent
LAYERS = [
    ("base", {"validation", "forking", "interrupt"}),
    ("models", {"models", "earth"}),
    ("problem", {"problem", "vehicle", "pathlimits", "airframe", "schema", "reachable"}),
    ("simulation", {"simulation"}),
    ("nlp", {"phases", "nlp"}),
    ("workflow", {"compare", "results", "plotting", "cli", "tvc", "loads", "stability",
                  "sensitivity", "study", "__init__", "__main__"}),
]


def layer_of(top):
    for k, (_, names) in enumerate(LAYERS):
        if top in names:
            return k
    raise AssertionError(f"module {top!r} is in no layer")


def imported(path):
    """Top-level names (module or subpackage of ascent_opt) a file imports, lazily too."""
    rel = path.relative_to(PKG).parts
    here = rel[:-1]  # the subpackage the file is in
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = list(here[: len(here) - (node.level - 1)])
            parts = base + (node.module.split(".") if node.module else [])
            if parts:
                yield parts[0]
            else:  # from . import name: a module, or a name of the package's __init__
                yield from (a.name if (PKG / a.name).is_dir() or (PKG / f"{a.name}.py").is_file()
                            else "__init__" for a in node.names)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("ascent_opt."):
            yield node.module.split(".")[1]


def test_every_module_imports_only_its_layer_and_the_ones_before():
    bad = []
    for path in PKG.rglob("*.py"):
        top = path.relative_to(PKG).parts[0].removesuffix(".py")
        own = layer_of(top)
        for name in imported(path):
            if layer_of(name) > own:
                bad.append(f"{path.relative_to(PKG)} imports {name} "
                           f"({LAYERS[layer_of(name)][0]} above {LAYERS[own][0]})")
    assert not bad, "\n".join(bad)
