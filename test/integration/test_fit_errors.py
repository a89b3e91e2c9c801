"""
`gait fit` errors that point the right way: each names the file, the field and the likely cause.

Issue 19, finding 6, by class: units that do not fit a person of --height, a time axis or frame
rate the events cannot use, damaged cells, and the TRC and CSV dialects other tools write (read
when unambiguous, else refused saying why). Errors are one line on stderr and exit 2.
"""

from conftest import gait
from gait_lab_synthetic import write_c3d, write_trc
import numpy as np
import pytest
from saddle_planner.gaitlab.events import analyse
from saddle_planner.gaitlab.markers import read_markers, UNITS
from saddle_planner.gaitlab.parameters_csv import read_parameters
from saddle_planner.model import SubjectParameters


SUBJECT = SubjectParameters()


def fit(tmp_path, *trials, height='1.71', extra=()):
    return gait('fit', *trials, '--height', height, *extra, '--out', tmp_path / 's.yaml')


def refused(result, tmp_path=None):
    """Assert exit 2, one line on stderr and no subject written; return the line."""
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert result.stderr.count('\n') == 1 and 'Traceback' not in result.stderr, result.stderr
    assert 'internal error' not in result.stderr
    if tmp_path is not None:
        assert not (tmp_path / 's.yaml').exists()
    return result.stderr


@pytest.fixture(scope='module')
def trc_lines(tmp_path_factory, walk):
    """Return the lines of the tab-separated TRC of `walk` (mm): 6 header lines, then frames."""
    path = tmp_path_factory.mktemp('walk') / 'walk.trc'
    write_trc(path, *walk)
    return path.read_text().splitlines()


def write_lines(path, lines, newline='\n'):
    path.write_bytes((newline.join(lines) + newline).encode())
    return path


def with_rows(lines, change):
    """Return the TRC lines with each frame's fields passed through change(fields)."""
    return lines[:6] + ['\t'.join(change(line.split('\t'))) for line in lines[6:]]


def in_units(path, time, markers, numbers, declared):
    """Write a TRC whose numbers are in `numbers` but whose Units field says `declared`."""
    write_trc(path, time, {k: v / UNITS[numbers] for k, v in markers.items()}, units='m')
    path.write_text(path.read_text().replace('\tm\t', f'\t{declared}\t', 1))
    return path


# ---- units that do not fit a person --------------------------------------------------------

@pytest.mark.parametrize('numbers, declared', [('mm', 'm'), ('cm', 'mm'), ('m', 'mm'),
                                               ('mm', 'cm'), ('cm', 'm')])
def test_a_units_field_the_body_contradicts_names_the_likely_unit(tmp_path, walk, numbers,
                                                                  declared):
    path = in_units(tmp_path / 'trial.trc', *walk, numbers, declared)
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}: Units says {declared} but the pelvis (L_IAS+R_IAS+L_IPS+R_IPS) is ' in line
    assert f'the data look like {numbers}; fix the Units field' in line
    # The fix it names is the fix: the same numbers with that Units field fit.
    fixed = in_units(tmp_path / 'fixed.trc', *walk, numbers, numbers)
    assert fit(tmp_path, fixed).returncode == 0


def test_the_issue_example_millimetres_declared_metres(tmp_path, walk):
    line = refused(fit(tmp_path, in_units(tmp_path / 't.trc', *walk, 'mm', 'm')))
    above = float(line.split(' is ')[1].split(' m above')[0])
    assert 900 < above < 1000                 # the pelvis some 950 "m" above the heels
    assert 'a person of --height 1.71 m' in line


def test_a_c3d_point_units_the_body_contradicts_is_named(tmp_path, walk):
    path = write_c3d(tmp_path / 'trial.c3d', *walk, units='m')
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}: POINT:UNITS says m but the pelvis' in line
    assert 'the data look like mm; fix the POINT:UNITS field' in line


def test_data_in_no_known_unit_say_what_to_check(tmp_path, walk):
    path = in_units(tmp_path / 'inches.trc', *walk, 'mm', 'mm')
    inches = with_rows(path.read_text().splitlines(), lambda f: f[:2] + [
        f'{float(v) / 25.4:.5f}' if v else '' for v in f[2:]])
    line = refused(fit(tmp_path, write_lines(path, inches)), tmp_path)
    assert 'in no unit (mm, cm, m) is this a person of --height 1.71 m: check --height, the ' \
           'Units field and --markers' in line


def test_markers_that_are_not_a_foot_are_named(tmp_path, walk, trc_lines):
    path = write_lines(tmp_path / 'trial.trc', trc_lines)
    line = refused(fit(tmp_path, path, extra=('--markers', 'left_toe=L_IAS')), tmp_path)
    assert 'the left heel (L_FCC) and toe (L_IAS) markers are 0.' in line
    assert "are these that foot's heel and toe markers? name them with --markers" in line


def test_the_height_sets_the_range_judged(walk, tmp_path):
    # A trial of the 1.71 m default is no 0.6 m person: with --height the check is tighter.
    path = tmp_path / 'trial.trc'
    write_trc(path, *walk)
    trial = read_markers(path)
    analyse(trial)
    analyse(trial, height=1.71)
    line = refused(fit(tmp_path, path, height='0.6'), tmp_path)
    assert 'a person of --height 0.6 m' in line


# ---- time axis and frame rate --------------------------------------------------------------

def _time(lines, change, rate=None):
    out = with_rows(lines, lambda f: [f[0], change(f)] + f[2:])
    if rate is not None:
        out[2] = out[2].replace('100.0\t100.0', f'{rate}\t{rate}', 1)
    return out


@pytest.mark.parametrize('case, message', [
    ('ms', 'DataRate says 100 Hz but the Time column steps 10 s a frame (0.1 Hz): the Time '
           'column is in ms? TRC time is in seconds: divide it by 1000'),
    ('ms_no_rate', 'the Time column steps 10 s a frame (0.1 Hz); allowed: 25 to 2000 Hz (gait '
                   'events need frames at most 40 ms apart); time in ms? TRC time is in '
                   'seconds'),
    ('frames', 'DataRate says 100 Hz but the Time column steps 1 s a frame (1 Hz): the Time '
               'column counts frames?'),
    ('disagree', 'DataRate says 120 Hz but the Time column steps 0.01 s a frame (100 Hz): fix '
                 'the one that is wrong'),
    ('1hz', 'DataRate and the Time column: 1 s a frame (1 Hz); allowed: 25 to 2000 Hz'),
    ('10khz', 'DataRate and the Time column: 0.0001 s a frame (10000 Hz); allowed: 25 to '
              '2000 Hz'),
    ('not_a_rate', "DataRate 'fast' is not a number"),
    ('jump', 'line 41: Time jumps 0.06 s from 0.33 s, where frames are 0.01 s apart: a row '
             'missing or two captures joined?'),
])
def test_a_time_axis_the_events_cannot_use_is_named(tmp_path, trc_lines, case, message):
    lines = {
        'ms': lambda: _time(trc_lines, lambda f: f'{float(f[1]) * 1000:.3f}'),
        'ms_no_rate': lambda: _time(trc_lines, lambda f: f'{float(f[1]) * 1000:.3f}', ''),
        'frames': lambda: _time(trc_lines, lambda f: f[0]),
        'disagree': lambda: _time(trc_lines, lambda f: f[1], '120.0'),
        '1hz': lambda: _time(trc_lines, lambda f: f[0], '1.0'),
        '10khz': lambda: _time(trc_lines, lambda f: f'{float(f[1]) / 100:.7f}', '10000.0'),
        'not_a_rate': lambda: _time(trc_lines, lambda f: f[1], 'fast'),
        'jump': lambda: trc_lines[:40] + trc_lines[45:],
    }[case]()
    path = write_lines(tmp_path / 'trial.trc', lines)
    line = refused(fit(tmp_path, path), tmp_path)
    assert line.startswith(f'gait fit: error: {path}') and message in line
    assert '`distance`' not in line


@pytest.mark.parametrize('rate', [1.0, 10.0, 5000.0])
def test_a_c3d_point_rate_the_events_cannot_use_is_named(tmp_path, walk, rate):
    path = write_c3d(tmp_path / 'trial.c3d', *walk, rate=rate)
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}: POINT:RATE {rate:g} Hz; allowed: 25 to 2000 Hz (gait events need ' \
           f'frames at most 40 ms apart)' in line


# ---- damaged cells -------------------------------------------------------------------------

def _cell(lines, row, column, value):
    out = list(lines)
    fields = out[row].split('\t')
    fields[column] = value
    out[row] = '\t'.join(fields)
    return out


@pytest.mark.parametrize('value, shown', [
    ('1e308', '1e+308 mm, far from the frames around it'), ('99999', '99999 mm, far from'),
    ('-5000', '-5000 mm, far from'), ('inf', 'inf mm, not a finite number'),
    ('-Infinity', '-inf mm, not a finite number'), ('1e309', 'inf mm, not a finite number'),
])
@pytest.mark.parametrize('marker', ['L_IAS', 'R_FCC'])
def test_a_damaged_cell_in_a_used_marker_is_named_with_its_line_and_value(
        tmp_path, trc_lines, value, shown, marker):
    names = [n for n in trc_lines[3].split('\t')[2:] if n]
    column = 2 + 3 * names.index(marker) + 1              # its Y, the file's vertical
    path = write_lines(tmp_path / 'trial.trc', _cell(trc_lines, 40, column, value))
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}: marker {marker}, line 41 (0.340 s): Y = {shown}' in line
    assert 'treadmill' not in line and 'never flat' not in line


def test_a_zero_written_for_a_missing_pelvis_marker_is_named(tmp_path, trc_lines):
    names = [n for n in trc_lines[3].split('\t')[2:] if n]
    column = 2 + 3 * names.index('L_IAS') + 1
    path = write_lines(tmp_path / 'trial.trc', _cell(trc_lines, 40, column, '0'))
    assert 'marker L_IAS, line 41 (0.340 s): Y = 0 mm, far from the frames around it' in \
        refused(fit(tmp_path, path), tmp_path)


def test_a_damaged_cell_in_a_marker_not_used_is_not_an_error(tmp_path, walk):
    time, markers = walk
    markers = dict(markers, L_ELBOW=markers['L_IAS'] + 0.3)
    markers['L_ELBOW'][40, 2] = 1e305             # 1e308 mm in the file
    path = tmp_path / 'trial.trc'
    write_trc(path, time, markers)
    result = fit(tmp_path, path)
    assert result.returncode == 0, result.stderr


def test_nan_written_as_text_is_a_gap(tmp_path, walk):
    time, markers = walk
    markers = {k: v.copy() for k, v in markers.items()}
    markers['L_FCC'][50:53] = np.nan
    empty = tmp_path / 'empty.trc'
    write_trc(empty, time, markers)
    lines = empty.read_text().splitlines()
    text = write_lines(tmp_path / 'nan.trc', lines[:6] + [
        '\t'.join(c if c or i < 2 else ('NaN', 'nan', '-nan')[i % 3] for i, c in
                  enumerate(line.split('\t'))) for line in lines[6:]])
    assert 'NaN' in text.read_text()
    a, b = fit(tmp_path, empty), fit(tmp_path, text)
    assert a.returncode == b.returncode == 0, (a.stderr, b.stderr)
    assert '3 gap frames filled' in b.stdout
    assert a.stdout.replace('empty.trc', 'nan.trc') == b.stdout


@pytest.mark.parametrize('value, cause', [
    ('#N/A', "marker R_FCC Y '#N/A' is not a number (leave the cells of a gap empty or write "
             'NaN)'),
    ('12,5', "marker R_FCC Y '12,5' is not a number (a decimal comma? TRC numbers take a decimal "
             'point)'),
])
def test_a_cell_that_is_not_a_number_is_named(tmp_path, trc_lines, value, cause):
    names = [n for n in trc_lines[3].split('\t')[2:] if n]
    column = 2 + 3 * names.index('R_FCC') + 1
    path = write_lines(tmp_path / 'trial.trc', _cell(trc_lines, 40, column, value))
    assert f'{path}:41: {cause}' in refused(fit(tmp_path, path), tmp_path)


def test_a_damaged_c3d_point_is_named_with_its_frame(tmp_path, walk):
    names = list(walk[1])
    path = write_c3d(tmp_path / 'trial.c3d', *walk, damage=(30, 'R_FCC', 2, 1e30))
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}: marker R_FCC, frame 31 (0.300 s): Z = 1e+30 mm, far from the frames ' \
           f'around it' in line
    assert 'R_FCC' in names


# ---- TRC dialects --------------------------------------------------------------------------

def _same_trial(a, b):
    assert list(a.markers) == list(b.markers)
    np.testing.assert_array_equal(a.time, b.time)
    for name in a.markers:
        np.testing.assert_array_equal(a.markers[name], b.markers[name])


@pytest.mark.parametrize('dialect', ['spaces', 'crlf', 'cr', 'trailing_tabs', 'header_case',
                                     'bom_crlf_spaces'])
def test_trc_dialects_read_as_the_tab_separated_file(tmp_path, trc_lines, dialect):
    original = read_markers(write_lines(tmp_path / 'tabs.trc', trc_lines))
    path = tmp_path / 'dialect.trc'
    if dialect == 'spaces':
        write_lines(path, [line.replace('\t', '  ') for line in trc_lines])
    elif dialect == 'crlf':
        write_lines(path, trc_lines, '\r\n')
    elif dialect == 'cr':
        write_lines(path, trc_lines, '\r')
    elif dialect == 'trailing_tabs':
        write_lines(path, trc_lines[:6] + [line + '\t\t\t' for line in trc_lines[6:]])
    elif dialect == 'header_case':
        lines = list(trc_lines)
        lines[0] = lines[0].replace('PathFileType', 'pathfiletype')
        lines[1] = lines[1].replace('DataRate', 'datarate').replace('Units', 'UNITS')
        lines[2] = lines[2].replace('\tmm\t', '\tMillimeters\t')
        write_lines(path, lines)
    else:
        path.write_bytes(b'\xef\xbb\xbf' + '\r\n'.join(
            line.replace('\t', ' ') for line in trc_lines).encode() + b'\r\n')
    _same_trial(original, read_markers(path))
    assert fit(tmp_path, path).returncode == 0


def test_a_space_separated_trc_with_an_empty_gap_is_refused_saying_why(tmp_path, walk):
    time, markers = walk
    markers = {k: v.copy() for k, v in markers.items()}
    markers['L_FCC'][50] = np.nan
    path = tmp_path / 'trial.trc'
    write_trc(path, time, markers)
    write_lines(path, [line.replace('\t', ' ') for line in path.read_text().splitlines()])
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}:57: 23 values for the 8 markers of line 4 (2 + 3 x 8 = 26) in a ' \
           f'space-separated TRC: a gap left empty, or a marker name with a space? write ' \
           f'NaN in a gap, or separate with tabs' in line


def test_values_beyond_the_named_markers_are_refused(tmp_path, trc_lines):
    path = write_lines(tmp_path / 'trial.trc', trc_lines[:6] + [
        line + '\t1.0\t2.0\t3.0' for line in trc_lines[6:]])
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}:7: values beyond the 8 markers of line 4 (field 27 of 29): a marker name ' \
           f'missing from line 4?' in line


def test_a_space_separated_header_that_does_not_line_up_is_refused(tmp_path, trc_lines):
    lines = [line.replace('\t', ' ') for line in trc_lines]
    lines[2] = lines[2].replace('100.0 100.0 ', '100.0 ', 1)
    path = write_lines(tmp_path / 'trial.trc', lines)
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}:3: 7 header values for the 8 fields of line 2 in a space-separated TRC: ' \
           f'which is Units?' in line


# ---- parameter CSV dialects ----------------------------------------------------------------

GOOD_CSV = ('speed,step_length,step_width,heel_strike_angle,stance_pct,trial\n'
            '0.9,0.6,0.1,20,62,a\n1.3,0.7,0.12,21.5,60,b\n')


@pytest.mark.parametrize('dialect', [
    'semicolons_decimal_commas', 'tabs', 'tabs_decimal_commas', 'quoted_decimal_commas',
    'bom_crlf', 'excel_sep_line', 'header_case_and_spaces', 'empty_columns_and_rows',
    'percent_signs'])
def test_csv_dialects_read_as_the_plain_file(tmp_path, dialect):
    text = {
        'semicolons_decimal_commas': GOOD_CSV.replace(',', ';').replace('.', ','),
        'tabs': GOOD_CSV.replace(',', '\t'),
        'tabs_decimal_commas': GOOD_CSV.replace(',', '\t').replace('.', ','),
        'quoted_decimal_commas': ''.join(
            ','.join(f'"{cell.replace(".", ",")}"' for cell in line.split(',')) + '\n'
            for line in GOOD_CSV.splitlines()),
        'bom_crlf': '\ufeff' + GOOD_CSV.replace('\n', '\r\n'),
        'excel_sep_line': 'sep=;\n' + GOOD_CSV.replace(',', ';').replace('.', ','),
        'header_case_and_spaces': GOOD_CSV.replace(
            'speed,step_length,step_width,heel_strike_angle,stance_pct,trial',
            'Speed, Step length ,STEP_WIDTH,Heel-strike angle,Stance_Pct,Trial'),
        'empty_columns_and_rows': GOOD_CSV.replace('\n', ',,\n') + ',,,,,,,,\n\n',
        'percent_signs': GOOD_CSV.replace(',62,', ',62%,').replace(',60,', ',60 %,'),
    }[dialect]
    plain = tmp_path / 'plain.csv'
    plain.write_text(GOOD_CSV)
    path = tmp_path / 'dialect.csv'
    path.write_bytes(text.encode())
    assert [vars(r) | {'path': ''} for r in read_parameters(path)] == \
        [vars(r) | {'path': ''} for r in read_parameters(plain)]
    assert fit(tmp_path, path).returncode == 0


@pytest.mark.parametrize('text, message', [
    (GOOD_CSV.replace('0.9,0.6,0.1', '0,9,0,6,0,1'),
     ':2: 9 fields under a header of 6: decimal commas in a file separated by commas? write '
     'decimal points, or separate the fields with semicolons'),
    (GOOD_CSV.replace('trial\n', 'trial,speed\n').replace(',a\n', ',a,1\n').replace(
        ',b\n', ',b,1\n'), ': column speed is named twice (columns 1 and 7)'),
    (GOOD_CSV.replace('0.9,0.6', '4.3,0.6'),
     ':2: speed 4.3; allowed: 0.1 to 3.0 m/s (km/h? the column is in m/s)'),
    (GOOD_CSV.replace('0.9,0.6', '0.9,66'),
     ':2: step_length 66.0; allowed: 0.1 to 1.5 m (cm? the column is in m)'),
    (GOOD_CSV.replace(',62,', ',0.62,'),
     ':2: stance_pct 0.62; allowed: 50.0 to 80.0 % of the gait cycle (a fraction? the column '
     'is in % of the gait cycle)'),
    (GOOD_CSV.replace('0.9,0.6', '0.9 m/s,0.6'),
     ":2: speed '0.9 m/s' is not a number (a unit in the cell? the column is in m/s, numbers "
     'only)'),
    (GOOD_CSV.replace('0.9,0.6', '"1,234.5",0.6'),
     ":2: speed '1,234.5' is not a number (thousands separators? write the number plain)"),
    (GOOD_CSV.replace(',0.1,20,62,a', ''),
     ':2: step_width is empty (2 fields under a header of 6)'),
    (GOOD_CSV.replace(',', '|'),
     ': missing column speed; required: speed, step_length, step_width, heel_strike_angle; '
     'optional: stance_pct, trial, subject (line 1, read as separated by commas, names '
     "'speed|step_length|step_width|heel_strike')"),
    (GOOD_CSV.replace('0.9,0.6', '1e308,0.6'), ':2: speed 1e+308; allowed: 0.1 to 3.0 m/s'),
    (GOOD_CSV.replace('0.9,0.6', 'nan,0.6'), ':2: speed nan; allowed: 0.1 to 3.0 m/s'),
], ids=['comma_file_decimal_commas', 'column_twice', 'km_h', 'cm', 'fraction', 'unit_in_cell',
        'thousands', 'short_row', 'other_separator', 'huge', 'nan'])
def test_csv_that_cannot_be_read_says_why(tmp_path, text, message):
    path = tmp_path / 'params.csv'
    path.write_text(text)
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}{message}' in line


def test_a_csv_in_a_windows_code_page_says_to_save_it_as_utf8(tmp_path):
    path = tmp_path / 'params.csv'
    path.write_bytes(GOOD_CSV.replace(',a\n', ',caf\xe9\n').encode('cp1252'))
    line = refused(fit(tmp_path, path), tmp_path)
    assert f'{path}: not UTF-8 text (byte 85); save it as "CSV UTF-8"' in line
