"""The command line's help: every option explained, with its default, and ``--version``."""

import argparse
import re

import pytest

from gsp_jax import __version__
from gsp_jax.cli import build_parser, main

#: Words that carry a unit or say the value has none, one of which every real-valued option's
#: help names (SI units, degrees only with --degrees; integer options are counts).
UNIT_WORDS = re.compile(r"\b(m|rad|N|Hz|HZ|m/s\^2|condition number|weight|fraction|seconds)\b")


def _commands():
    parser = build_parser()
    (subparsers,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return parser, subparsers.choices


def test_every_option_has_help_and_real_options_a_unit():
    parser, commands = _commands()
    assert set(commands) >= {"paper", "forces", "workspace", "optimise", "calibrate"}
    for name, command in [("gsp-jax", parser), *commands.items()]:
        assert command.description, name
        for action in command._actions:
            if isinstance(action, argparse._HelpAction | argparse._SubParsersAction):
                continue
            where = f"{name} {'/'.join(action.option_strings) or action.dest}"
            assert action.help, where
            if action.type is float:
                assert UNIT_WORDS.search(action.help), where


def test_help_shows_defaults_once(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["forces", "--help"])
    assert exit_info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps lines
    assert "(default: 20)" in text  # --dense, appended by the formatter
    assert "(default: 9.80665)" in text  # --gravity
    assert "default: None" not in text and "default: False" not in text
    with pytest.raises(SystemExit):
        main(["optimise", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 4)" in text and "(default 4)" not in text  # --starts, by the formatter
    assert "seeds the extra starts (default: 0)" in text  # a default of 0 is shown too


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"gsp-jax {__version__}"
