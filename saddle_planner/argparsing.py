"""The command-line parser of every executable: a bad argument is one line, never a usage dump."""

import argparse
import sys


class OneLineParser(argparse.ArgumentParser):
    """argparse, but an error is `prog: error: what` alone on stderr, exit status 2."""

    def error(self, message):
        """Print one line naming the problem (and where to look for help) and exit 2."""
        print(f'{self.prog}: error: {message} (see {self.prog} --help)', file=sys.stderr)
        sys.exit(2)


class DefaultsShown(argparse.HelpFormatter):
    """Help that states each option's default, where it has one."""

    def _get_help_string(self, action):
        text = action.help or ''
        if action.default not in (None, False, argparse.SUPPRESS) and '(default' not in text:
            text += ' (default: %(default)s)'
        return text
