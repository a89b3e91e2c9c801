"""The README's parameter table is the one the parameter specs make, row for row."""

from conftest import REPO
from saddle_planner.node.parameters import parameter_table, SPECS


def test_readme_parameter_table_is_generated_from_the_specs():
    readme = (REPO / 'README.md').read_text()
    assert parameter_table() in readme, (
        'README parameter table differs from SPECS; paste the output of '
        'python -c "from saddle_planner.node.parameters import parameter_table as t; '
        'print(t())"')
    assert all(f'`{spec.name}`' in readme for spec in SPECS)
