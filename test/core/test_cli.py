"""The 'ascento' front door: every plugin is listed; a broken one is reported, not fatal."""
import subprocess
import sys
from importlib.metadata import EntryPoint

import pytest

from ascento_core import cli


def test_help_lists_the_commands():
    result = subprocess.run([sys.executable, "-m", "ascento_core.cli", "--help"], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    for command in ("bench", "can", "teleop"):
        assert command in result.stdout


def test_broken_plugin_is_listed_and_fails_loudly(monkeypatch, capsys):
    broken = EntryPoint(name="ghost", value="ascento_no_such_module:add_parser",
                        group="ascento.commands")
    monkeypatch.setattr(cli, "entry_points", lambda group: [broken] if group == "ascento.commands" else [])
    parser = cli.build_parser()
    assert "unavailable" in parser.format_help()
    assert cli.main(["ghost"]) == 1
    assert "ascento_no_such_module" in capsys.readouterr().err


def test_no_command_prints_help_and_fails(capsys):
    assert cli.main([]) == 2
    assert "usage: ascento" in capsys.readouterr().out
