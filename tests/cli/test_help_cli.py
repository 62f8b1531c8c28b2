"""``--help`` of every command shows every option whole with its default (issue 12, item 3).

Rendered at 80 and 120 columns: every option name appears whole (never cut), a flag takes
no value (no ``<bool>``), every option with a default shows it (``[default: ...]``), and
every help text appears whole (nothing read as markup), its sentences rewrapped, not broken
where the source code broke its lines.
"""

from __future__ import annotations

import re

import pytest
import typer

from eegctl.cli.main import app

COMMANDS = ("info", "sample-data", "identify", "validate", "run", "control", "report", "batch", "fetch", "demo")


def _flat(text: str) -> str:
    return " ".join(text.split())


def _render(command: str, width: int, monkeypatch) -> str:
    from typer.testing import CliRunner

    monkeypatch.setenv("COLUMNS", str(width))
    res = CliRunner().invoke(app, [command, "--help"], terminal_width=width)
    assert res.exit_code == 0, res.output
    return res.output


def _params(command: str) -> list:
    cmd = typer.main.get_command(app).commands[command]  # type: ignore[attr-defined]
    return [p for p in cmd.params if p.name != "help"]


@pytest.mark.parametrize("width", [80, 120])
@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_every_option_whole_with_its_default(command, width, monkeypatch):
    text = _render(command, width, monkeypatch)
    flat = _flat(text)
    assert "…" not in text and "<bool>" not in text, text
    for p in _params(command):
        if p.param_type_name == "option":
            for name in (*p.opts, *p.secondary_opts):
                assert re.search(rf"(?<![\w-]){re.escape(name)}(?![\w-])", text), (name, text)
            if not p.is_flag and p.default is not None and p.show_default is not False:
                default = p.default.value if hasattr(p.default, "value") else p.default
                assert re.search(rf"\[default: {re.escape(str(default))}[;\]]", flat), (p.opts, text)
            if not p.is_flag and p.default is None and p.help and "default" in p.help.lower():
                assert re.search(r"default:? \S", p.help), p.help  # names its value
        if p.help:
            assert _flat(p.help) in flat, (p.help, text)  # whole: nothing eaten as markup


@pytest.mark.parametrize("command", COMMANDS)
def test_help_rewraps_the_description(command, monkeypatch):
    """The description's sentences flow: no line is cut short where the docstring broke it."""
    text = _render(command, 120, monkeypatch)
    doc = typer.main.get_command(app).commands[command].help or ""  # type: ignore[attr-defined]
    for para in doc.split("\n\n"):
        assert _flat(para) in _flat(text), para
    head = re.split(r"\n(?:Arguments|Options):", text)[0]
    paras = [[ln for ln in block.splitlines() if ln.strip()] for block in head.split("\n\n")[1:]]
    width = max(len(ln) for block in paras for ln in block)
    for block in paras:
        for a, b in zip(block, block[1:], strict=False):
            # a wrapped line is full: the next word would not have fitted on it
            assert len(a) + 1 + len(b.split()[0]) > width - 2, (a, b)
