"""The README's table of sub-commands: every sub-command in it, every example parses, and
those that need no file of the user's run as written."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from support import subcommands

from hybridpm.cli.main import build_parser, main

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
ROWS = dict(re.findall(r"^\| `([a-z-]+)` \| .* \| `(hybridpm [^`]+)` \|$", README, re.M))

#: Examples that read files of the user's (their commands' own tests make those files), start
#: a server (tests/app/test_start.py) or run for many seconds (their own tests run small cases).
NOT_RUN = {
    "calibrate": "reads measured.csv and nominal.json",
    "check-trajectory": "reads machine.json and path.csv",
    "setpoints": "reads machine.json",
    "tolerance": "reads machine.json",
    "render": "reads run.ikd",
    "serve": "starts the server",
    "optimize": "a whole optimisation",
    "compile-kernels": "compiles for a minute on a new machine",
    "design-study": "a grid of workspaces and their plots",
}


def test_the_table_lists_every_sub_command_once():
    assert sorted(ROWS) == sorted(subcommands(build_parser()))
    assert set(NOT_RUN) <= set(ROWS)


@pytest.mark.parametrize("name", sorted(ROWS))
def test_each_example_is_a_valid_command_line_of_its_sub_command(name):
    words = shlex.split(ROWS[name])
    assert words[:2] == ["hybridpm", name]
    args = build_parser().parse_args(words[1:])  # argparse exits on an unknown option
    assert callable(args.run)


@pytest.mark.parametrize("name", sorted(set(ROWS) - set(NOT_RUN)))
def test_each_self_contained_example_runs_as_written(name, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # where the example writes its files
    assert main(shlex.split(ROWS[name])[1:]) == 0, capsys.readouterr().err
