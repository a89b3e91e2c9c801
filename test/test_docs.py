"""The README's parameter table is the one the specs make; its topic table names the contract's."""

from conftest import REPO
from saddle_planner.node.parameters import parameter_table, SPECS


def test_readme_parameter_table_is_generated_from_the_specs():
    readme = (REPO / 'README.md').read_text()
    assert parameter_table() in readme, (
        'README parameter table differs from SPECS; paste the output of '
        'python -c "from saddle_planner.node.parameters import parameter_table as t; '
        'print(t())"')
    assert all(f'`{spec.name}`' in readme for spec in SPECS)


def test_readme_topic_table_names_every_topic_of_the_session_contract():
    from saddle_planner import session
    readme = (REPO / 'README.md').read_text()
    table = readme[readme.index('### Topics'):readme.index('### Services')]
    missing = [spec.name for spec in session.TOPICS if spec.direction in ('in', 'out')
               and f'`{spec.name}`' not in table]
    assert not missing
