"""The README's table of sub-commands: every sub-command in it, every example parses."""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

import pytest

from hybridpm.cli.main import build_parser

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
ROWS = dict(re.findall(r"^\| `([a-z-]+)` \| .* \| `(hybridpm [^`]+)` \|$", README, re.M))


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_the_table_lists_every_sub_command_once():
    assert sorted(ROWS) == sorted(_subcommands())


@pytest.mark.parametrize("name", sorted(ROWS))
def test_each_example_is_a_valid_command_line_of_its_sub_command(name):
    words = shlex.split(ROWS[name])
    assert words[:2] == ["hybridpm", name]
    args = build_parser().parse_args(words[1:])  # argparse exits on an unknown option
    assert callable(args.run)
