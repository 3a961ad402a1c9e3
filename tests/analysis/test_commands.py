"""Every analysis command is listed by `python3 -m analysis` on one line, and its --help
explains every option."""
import argparse
import importlib
import pkgutil
import subprocess
import sys

import pytest

import analysis
from helpers import ROOT_DIR


def command_modules():
    """The modules of the package that have a command line (build_parser and main)."""
    names = []
    for info in pkgutil.iter_modules(analysis.__path__):
        if info.name.startswith("_"):
            continue
        m = importlib.import_module("analysis." + info.name)
        if hasattr(m, "build_parser") and hasattr(m, "main"):
            names.append(info.name)
    return sorted(names)


COMMANDS = [name for name, _ in analysis.COMMANDS]


def test_every_command_is_listed_once_on_one_line():
    assert sorted(COMMANDS) == command_modules()
    r = subprocess.run([sys.executable, "-m", "analysis"], cwd=ROOT_DIR, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0
    lines = r.stdout.splitlines()
    for name in COMMANDS:
        at = [i for i, line in enumerate(lines) if line.split()[:1] == [name] and line.startswith("  ")]
        assert len(at) == 1, name
        summary = lines[at[0]][len("  ") + len(name):].strip()
        assert summary, name
        following = lines[at[0] + 1] if at[0] + 1 < len(lines) else ""
        # the next line is another command or the end of the list, not a continuation
        assert following == "" or following.split()[0] in COMMANDS, (name, following)


@pytest.mark.parametrize("name", COMMANDS)
def test_help_explains_every_option(name):
    parser = importlib.import_module("analysis." + name).build_parser()
    r = subprocess.run([sys.executable, "-m", "analysis." + name, "--help"], cwd=ROOT_DIR, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and "usage:" in r.stdout, r.stderr
    for action in parser._actions:
        what = action.option_strings or [action.dest]
        assert action.help and action.help != argparse.SUPPRESS and len(action.help.split()) >= 2, (name, what)
        if action.option_strings:
            assert action.option_strings[0] in r.stdout, (name, what)
