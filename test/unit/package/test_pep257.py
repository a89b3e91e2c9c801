"""pep257 docstrings over the package as ament runs it."""

import pytest


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    from ament_pep257.main import main
    rc = main(argv=['.', 'test'])
    assert rc == 0, 'Found code style errors / warnings'
