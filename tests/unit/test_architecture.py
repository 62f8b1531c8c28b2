"""The layer picture of CONVENTIONS.md stays true: imports only flow to the left."""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "eegctl"

# layer rank: a module may import eegctl modules of a lower or equal rank only
RANK = {
    "errors": 0, "io": 1, "simulate": 1, "preprocess": 2, "identify": 3, "model": 3,
    "control": 4, "evaluate": 5, "report": 6, "pipeline": 7, "cli": 8,
}
FORBIDDEN_PAIRS = {("identify", "model"), ("model", "identify"), ("io", "simulate")}


def _imports(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    try:
        pkg_parts = path.relative_to(PKG.parent).with_suffix("").parts
    except ValueError:  # a file outside the package (the self-test)
        pkg_parts = ()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg_parts[: len(pkg_parts) - node.level]
                yield ".".join(base + ((node.module,) if node.module else ()))
            elif node.module:
                yield node.module


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "eegctl" or len(parts) < 2:
        return None
    return parts[1] if parts[1] in RANK else None


MODULES = sorted(p for p in PKG.rglob("*.py") if p.name != "__init__.py" or p.parent != PKG)


def violations(path: Path, own: str) -> list[str]:
    """Import-rule violations of the module at ``path`` that belongs to layer ``own``."""
    found = []
    for mod in _imports(path):
        top = mod.split(".")[0]
        if top == "mne" and own != "io":
            found.append(f"{path.name} imports MNE outside eegctl/io")
        if top in ("typer", "rich", "click") and own != "cli":
            found.append(f"{path.name} imports {top} outside eegctl/cli")
        layer = _layer(mod)
        if layer is None or layer == own:
            continue
        # io may use the simulate layer only for the bundled synthetic sample
        if (own, layer) == ("io", "simulate") and path.name == "sample.py":
            continue
        if (own, layer) in FORBIDDEN_PAIRS or RANK[layer] > RANK[own]:
            found.append(f"{path} ({own}) imports {mod} ({layer}): layers flow one way")
    return found


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_layers(path):
    own = path.relative_to(PKG).parts[0].removesuffix(".py")
    if own in RANK:
        assert violations(path, own) == []


def test_the_rule_catches_violations(tmp_path):
    bad = tmp_path / "x.py"
    bad.write_text("from eegctl.cli.main import app\nimport mne\nfrom eegctl.model import NGRC\nimport rich\n")
    found = violations(bad, "identify")
    assert len(found) == 4, found
    assert violations(bad, "cli") == ["x.py imports MNE outside eegctl/io"]
