"""`gait compare` end to end: the default subject against the bundled norms: JSON, table, plots."""

import json

from conftest import COMPARE_SPEEDS, gait
import pytest

from saddle_planner.norms import load_norms


@pytest.mark.parametrize('subject', [None, 'config/subjects/tall_subject.yaml'])
def test_gait_compare_json(subject):
    result = gait('compare', '--json', *(['--subject', subject] if subject else []))
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    rows = report['rows']
    assert {r['speed'] for r in rows} == set(COMPARE_SPEEDS)
    assert {r['quantity'] for r in rows} == set(load_norms().quantities)
    for row in rows:
        assert row['source'] is None or row['source'] in report['sources']
        if row['source'] is not None:
            assert row['in_band'] == (row['low'] <= row['planner'] <= row['high'])
    if subject:
        assert report['body_height'] == 1.86
        heel = [r for r in rows if r['quantity'] == 'heel_height' and r['source']][0]
        assert heel['planner'] == pytest.approx(0.12 * 1.86, abs=3e-3)
    assert report['curves'] and all(0.0 <= c['inside_pct'] <= 100.0 for c in report['curves'])


def test_gait_compare_table_and_plots(tmp_path):
    result = gait('compare', '--speeds', '1.3,1.7', '--plot', str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert 'foot pitch at toe-off' in result.stdout and 'schreiber2019' in result.stdout
    pngs = sorted(tmp_path.glob('compare_*.png'))
    assert [p.name for p in pngs] == sorted(
        ['compare_foot_pitch.png', 'compare_heel_height.png', 'compare_toe_clearance.png',
         'compare_foot_path.png', 'compare_com_vertical_acceleration.png', 'compare_hip.png',
         'compare_knee.png', 'compare_ankle.png', 'compare_pelvic_list.png'])
    assert all(p.stat().st_size > 20000 for p in pngs)


def test_gait_compare_bad_speed_is_one_line():
    result = gait('compare', '--speeds', '1.3,fast')
    assert result.returncode == 2
    assert result.stderr.strip().count('\n') == 0 and "'fast'" in result.stderr
