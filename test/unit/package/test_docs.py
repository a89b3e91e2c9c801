"""The README's parameter table is the one the specs make; its topic table names the contract's."""

from conftest import REPO
from saddle_planner.settings import parameter_table, replace_parameter_table, SPECS


def test_readme_parameter_table_is_generated_from_the_specs():
    readme = (REPO / 'README.md').read_text()
    assert parameter_table() in readme, (
        'README parameter table differs from SPECS; rewrite it with '
        '`python -m saddle_planner.settings README.md`')
    assert replace_parameter_table(readme) == readme
    assert all(f'`{spec.name}`' in readme for spec in SPECS)


def test_the_readme_subject_rows_come_from_the_subject_table():
    from saddle_planner.model.subject import SUBJECT_KEYS
    rows = {line.split('|')[1].strip(): line for line in parameter_table().splitlines()[2:]}
    for key in SUBJECT_KEYS:
        row = rows[f'`subject.{key.name}`']
        assert row.endswith(f'| {key.description} |'), row
        if key.low is not None:
            assert f'| {key.low:g} to {key.high:g} |' in row, row


def test_rewriting_the_readme_table_keeps_the_text_around_it():
    table = parameter_table()
    stale = table.replace('| `rate_hz` |', '| `rate_hz_old` |') + '| `gone` | bool |\n'
    text = 'before\n\n' + stale + '\nafter\n'
    assert replace_parameter_table(text) == 'before\n\n' + table + '\nafter\n'


def test_readme_topic_table_names_every_topic_of_the_session_contract():
    from saddle_planner import session
    readme = (REPO / 'README.md').read_text()
    table = readme[readme.index('### Topics'):readme.index('### Services')]
    missing = [spec.name for spec in session.TOPICS if spec.direction in ('in', 'out')
               and f'`{spec.name}`' not in table]
    assert not missing
