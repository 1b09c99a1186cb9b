"""Fails when row-following error gets worse than the committed baseline (tests/regression/baseline.json)."""

import pytest

from agritwin.runner.regress import CASES, compare, load_baseline, run_case


@pytest.mark.parametrize("name", list(CASES))
def test_row_following_not_worse_than_baseline(name):
    problems = compare(name, run_case(name), load_baseline())
    assert not problems, "; ".join(problems)
