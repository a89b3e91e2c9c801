"""The `gait` command line's own description: its docstring names every command it has."""

import argparse

from conftest import GAIT_COMMANDS


def subcommands(parser):
    """Return {name: sub-parser} of an argparse parser's sub-commands."""
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(actions[0].choices) if actions else {}


def test_the_module_docstring_names_every_command():
    from saddle_planner.cli import gait as cli
    commands = subcommands(cli.build_parser())
    assert tuple(commands) == GAIT_COMMANDS
    names = [f'`{name}`' for name in commands if name != 'bag']
    names += [f'`bag {name}`' for name in subcommands(commands['bag'])]
    text = ' '.join(cli.__doc__.split())
    assert [name for name in names if name not in text] == [], text
