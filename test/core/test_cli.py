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


@pytest.mark.parametrize("argv, torch_expected", [
    (["sim", "--help"], False), (["bench", "sim", "--help"], False),
    (["policy", "--help"], False), (["train", "--help"], True)])
def test_a_command_imports_only_its_own_plugin(argv, torch_expected):
    # The sim and the policy node must not pay torch's import (about 1 s and 200 MB) because
    # the training plugins are installed beside them.
    probe = ("import sys\nfrom ascento_core import cli\ntry:\n    cli.main(sys.argv[1:])\n"
             "except SystemExit:\n    pass\nprint('TORCH', 'torch' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True, text=True,
                            timeout=120)
    assert "usage: ascento" in result.stdout, result.stderr
    assert f"TORCH {torch_expected}" in result.stdout
