"""The README's interface table names every parameter the node declares."""

from conftest import REPO
from saddle_planner.node.parameters import SPECS


def test_readme_lists_every_parameter():
    readme = (REPO / 'README.md').read_text()
    missing = [spec.name for spec in SPECS if f'`{spec.name}`' not in readme]
    assert not missing
