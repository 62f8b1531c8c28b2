"""Fast start: ``import eegctl`` and the CLI's help load no heavy library (issue 15, item 7).

Each check runs in a fresh interpreter and inspects ``sys.modules``. The public names still
resolve: lazily, on first use (scientific-python SPEC 1).
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("pandas", "pyarrow", "dask", "matplotlib", "scipy", "sklearn", "mne", "seaborn", "jinja2", "numba")
COMMANDS = ("info", "sample-data", "identify", "validate", "run", "control", "report", "batch", "demo")
PACKAGES = ("io", "simulate", "preprocess", "identify", "model", "control", "evaluate", "report")


def _loaded_after(code: str) -> list[str]:
    """The heavy top-level modules loaded after running ``code`` in a fresh interpreter."""
    probe = (
        "import contextlib, io, json, sys\n"
        f"with contextlib.redirect_stdout(io.StringIO()):\n    {code}\n"
        f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_eegctl_loads_no_heavy_library():
    assert _loaded_after("import eegctl") == []


def test_import_of_every_subpackage_loads_no_heavy_library():
    assert _loaded_after("import " + ", ".join(f"eegctl.{p}" for p in PACKAGES)) == []


def test_eegctl_help_loads_no_heavy_library():
    assert _loaded_after("from eegctl.cli.main import main; main(['--help'])") == []


@pytest.mark.parametrize("command", COMMANDS)
def test_command_help_loads_no_heavy_library(command):
    assert _loaded_after(f"from eegctl.cli.main import main; main([{command!r}, '--help'])") == []


def test_info_of_an_edf_loads_no_heavy_library():
    """``eegctl info`` on an EDF reads its header with eegctl's own reader: no MNE, no scipy."""
    sample = Path(__file__).resolve().parents[2] / "data" / "chb00_01.edf"
    code = f"from eegctl.cli.main import main; assert main(['info', {str(sample)!r}]) == 0"
    assert _loaded_after(code) == []


def test_the_check_sees_a_heavy_import():
    assert _loaded_after("import eegctl.identify.kramers_moyal") != []


def test_every_public_name_resolves():
    import eegctl

    assert set(eegctl.__all__) <= set(dir(eegctl))
    for name in eegctl.__all__:
        assert getattr(eegctl, name) is not None, name
    namespace: dict = {}
    exec("from eegctl import *", namespace)  # noqa: S102 - the star import of the public API
    assert {"run_identify", "KramersMoyal", "read_info", "__version__"} <= set(namespace)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_subpackage_name_resolves(package):
    mod = importlib.import_module(f"eegctl.{package}")
    assert mod.__all__, package
    for name in mod.__all__:
        assert getattr(mod, name) is not None, f"eegctl.{package}.{name}"
    with pytest.raises(AttributeError):
        _ = mod.no_such_name


def test_version_comes_from_the_version_module():
    import eegctl
    from eegctl._version import __version__

    assert eegctl.__version__ == __version__
    out = subprocess.run([sys.executable, "-m", "eegctl.cli.main", "--version"], capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == f"eegctl {__version__}"
