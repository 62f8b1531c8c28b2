"""The layer picture of CONVENTIONS.md stays true: imports only flow to the left.

Every way a module can reach another is checked: ``import``/``from`` statements (absolute or
relative, at module top or inside functions), ``import eegctl`` and ``from eegctl import X``
(the top-level ``__init__`` re-exports the public API: no layer below ``pipeline`` may import
through it), ``importlib.import_module``/``__import__`` with a literal name, module paths held
as strings (a hand-written lazy ``__getattr__`` table) and the lazy-loading stubs
(``__init__.pyi``, read by ``lazy_loader.attach_stub``).
"""

import ast
import re
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "eegctl"

# layer rank: a module may import eegctl modules of a lower or equal rank only
RANK = {
    "errors": 0, "options": 0, "seeds": 0, "_version": 0,
    "io": 1, "simulate": 1, "preprocess": 2, "identify": 3, "model": 3,
    "control": 4, "evaluate": 5, "results": 6, "report": 7, "pipeline": 8, "cli": 9,
}
FORBIDDEN_PAIRS = {("identify", "model"), ("model", "identify"), ("io", "simulate")}
BASE_THIRD_PARTY = {"numpy"}  # all that the rank-0 layers may import besides the stdlib
MODULE_STRING = re.compile(r"eegctl(\.[A-Za-z_]\w*)+")


def _is_submodule(parts: tuple[str, ...]) -> bool:
    path = PKG.parent.joinpath(*parts)
    return path.is_dir() or path.with_suffix(".py").is_file()


def _module_parts(path: Path) -> tuple[str, ...]:
    """``("eegctl", "identify", "series")`` for eegctl/identify/series.py (``__init__`` kept, so
    a relative import of level 1 resolves to the package, as Python does)."""
    try:
        return path.relative_to(PKG.parent).with_suffix("").parts
    except ValueError:  # a file outside the package (the self-test names its module)
        return ()


def _from_import(base: tuple[str, ...], names: list[str]):
    """Modules that ``from <base> import names`` reaches: ``eegctl.x`` for a submodule ``x``,
    else the package itself (an attribute of its ``__init__``)."""
    for name in names:
        sub = (*base, name)
        yield ".".join(sub) if _is_submodule(sub) else ".".join(base)


def _call_name(node: ast.Call) -> str:
    f = node.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def _imports(path: Path, module: str | None = None):
    """Every eegctl (or other) module that the file at ``path`` imports, in any form."""
    tree = ast.parse(path.read_text(), filename=str(path))
    parts = tuple(module.split(".")) if module else _module_parts(path)
    seen: set[int] = set()  # string arguments of import calls (not module strings again)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = parts[: len(parts) - node.level] + (tuple(node.module.split(".")) if node.module else ())
            else:
                base = tuple(node.module.split(".")) if node.module else ()
            if base and base[0] == "eegctl":
                yield from _from_import(base, [a.name for a in node.names])
            elif base:
                yield ".".join(base)
        elif isinstance(node, ast.Call) and _call_name(node) in ("import_module", "__import__"):
            seen.update(id(a) for a in [*node.args, *(k.value for k in node.keywords)])
            if node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                name = node.args[0].value
                package = next((k.value.value for k in node.keywords if k.arg == "package"
                                and isinstance(k.value, ast.Constant)), None)
                if name.startswith(".") and isinstance(package, str):
                    level = len(name) - len(name.lstrip("."))
                    pkg = package.split(".")
                    name = ".".join(pkg[: len(pkg) - level + 1] + [name.lstrip(".")])
                yield name
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in seen:
            if MODULE_STRING.fullmatch(node.value):  # a module path kept as a string
                yield node.value


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "eegctl" or len(parts) < 2:
        return None
    return parts[1] if parts[1] in RANK else None


MODULES = sorted(
    p for p in [*PKG.rglob("*.py"), *PKG.rglob("*.pyi")]
    if not (p.parent == PKG and p.stem == "__init__")  # the public API may re-export anything
)


def violations(path: Path, own: str, module: str | None = None) -> list[str]:
    """Import-rule violations of the file at ``path`` that belongs to layer ``own``.

    ``module`` is its dotted name (default: from its place in the package), which relative
    imports resolve against.
    """
    found = []
    for mod in _imports(path, module):
        top = mod.split(".")[0]
        if top == "mne" and own != "io":
            found.append(f"{path.name} imports MNE outside eegctl/io")
        if top in ("typer", "rich", "click") and own != "cli":
            found.append(f"{path.name} imports {top} outside eegctl/cli")
        if (RANK[own] == 0 and top != "eegctl" and top not in sys.stdlib_module_names
                and top not in BASE_THIRD_PARTY):
            found.append(f"{path.name} ({own}) imports {top}: a base layer uses only the stdlib and numpy")
        if mod == "eegctl.cli.main":  # the entry point: commands use eegctl.cli.app
            found.append(f"{path} ({own}) imports the console script eegctl.cli.main")
            continue
        if mod == "eegctl":
            if RANK[own] < RANK["pipeline"]:
                found.append(f"{path} ({own}) imports through eegctl/__init__: import the module itself")
            continue
        layer = _layer(mod)
        if layer is None or layer == own:
            continue
        # io may use the simulate layer only for the bundled synthetic sample
        if (own, layer) == ("io", "simulate") and path.name == "sample.py":
            continue
        if (own, layer) in FORBIDDEN_PAIRS or RANK[layer] > RANK[own]:
            found.append(f"{path} ({own}) imports {mod} ({layer}): layers flow one way")
    return found


def _own(path: Path) -> str:
    return path.relative_to(PKG).parts[0].removesuffix(".pyi").removesuffix(".py")


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_layers(path):
    own = _own(path)
    assert own in RANK, f"{path.relative_to(PKG)}: add the layer {own!r} to RANK"
    assert violations(path, own) == []


def test_stubs_name_the_lazy_modules():
    """Each lazily loaded package lists its names in an ``__init__.pyi`` (checked above)."""
    for init in PKG.rglob("__init__.py"):
        if "attach_stub" in init.read_text():
            assert init.with_suffix(".pyi").is_file(), init


# --- the test of the test: one probe per form of import --------------------------------------

PROBES = {  # source -> what the probe (a module of eegctl.identify) must be caught for
    "from eegctl.cli.main import app": "the console script eegctl.cli.main",
    "from eegctl.cli.app import app": "eegctl.cli.app (cli)",
    "import mne": "MNE outside eegctl/io",
    "from eegctl.model import NGRC": "eegctl.model (model)",
    "import rich": "rich outside eegctl/cli",
    "import eegctl": "through eegctl/__init__",
    "from eegctl import KramersMoyal": "through eegctl/__init__",
    "from eegctl import __version__": "through eegctl/__init__",
    "from eegctl import report": "eegctl.report (report)",
    "from .. import pipeline": "eegctl.pipeline (pipeline)",
    "from .. import run_identify": "through eegctl/__init__",
    "from ..report.html import Report": "eegctl.report.html (report)",
    "def f():\n    from eegctl.pipeline.identify import run_identify": "eegctl.pipeline.identify (pipeline)",
    "import importlib\nimportlib.import_module('eegctl.report.render')": "eegctl.report.render (report)",
    "from importlib import import_module\nimport_module('.render', package='eegctl.report')":
        "eegctl.report.render (report)",
    "__import__('eegctl.cli')": "eegctl.cli (cli)",
    "_LAZY = {'Report': 'eegctl.report.html'}\ndef __getattr__(name):\n    ...":
        "eegctl.report.html (report)",
}


@pytest.mark.parametrize("source", list(PROBES), ids=range(len(PROBES)))
def test_each_form_of_import_is_caught(tmp_path, source):
    probe = tmp_path / "probe.py"
    probe.write_text(source + "\n")
    found = violations(probe, "identify", module="eegctl.identify.probe")
    assert len(found) == 1 and PROBES[source] in found[0], found


def test_a_lazy_stub_is_checked(tmp_path):
    stub = tmp_path / "__init__.pyi"
    stub.write_text("from .series import identify_series\nfrom ..control import run_closed_loop\n")
    found = violations(stub, "identify", module="eegctl.identify.__init__")
    assert len(found) == 1 and "eegctl.control (control)" in found[0], found


def test_allowed_imports_pass(tmp_path):
    ok = tmp_path / "ok.py"
    ok.write_text(
        "import numpy as np\nfrom eegctl.errors import InputError\nfrom eegctl import errors, options\n"
        "from . import series\nfrom .basis import monomials\nfrom .. import seeds\n"
        "from eegctl._version import __version__\n"
    )
    assert violations(ok, "identify", module="eegctl.identify.ok") == []
    assert violations(ok, "pipeline", module="eegctl.pipeline.ok") == []
    top = tmp_path / "top.py"
    top.write_text("import eegctl\nfrom eegctl import __version__\n")
    assert violations(top, "pipeline", module="eegctl.pipeline.top") == []  # pipeline and cli may
    cli = tmp_path / "cmd.py"
    cli.write_text("from eegctl.cli.app import console\nfrom eegctl.cli.main import main\n")
    assert len(violations(cli, "cli", module="eegctl.cli.cmd")) == 1  # no cycle with the entry point


def test_base_layers_use_only_the_stdlib_and_numpy(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("import json\nimport numpy as np\nfrom scipy import stats\n")
    found = violations(probe, "seeds", module="eegctl.seeds")
    assert len(found) == 1 and "imports scipy" in found[0], found
