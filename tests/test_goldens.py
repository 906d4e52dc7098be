"""Today's engines against the goldens frozen before the one-step rewrite (``tests/goldens``):
every summary figure and every stored trace column of the Focus on UDDS, US06 and a hilly
cycle, both methods, rtol 1e-9. None of these runs reaches the SOC floor, so none of them is
changed by the rule that the floor ends the drive."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import REPO, focus_run_for_golden
from tests.goldens.freeze import CYCLES, METHODS, ROW_STRIDE, golden_cycle

GOLDENS = REPO / "tests" / "goldens"


@pytest.mark.parametrize("name", CYCLES)
@pytest.mark.parametrize("method", METHODS)
def test_results_match_the_frozen_goldens(focus, name, method):
    summary, trace = focus_run_for_golden(focus, golden_cycle(name), method)
    expected_summary = json.loads((GOLDENS / f"focus-{name}-{method}.json").read_text())
    for key, expected in expected_summary.items():
        np.testing.assert_allclose(summary[key], expected, rtol=1e-9, atol=1e-9, equal_nan=True, err_msg=key)
    expected_trace = np.load(GOLDENS / f"focus-{name}-{method}.npz")
    for column in expected_trace.files:
        got = trace[column][:: ROW_STRIDE[method]]
        np.testing.assert_allclose(got, expected_trace[column], rtol=1e-9, atol=1e-9, err_msg=column)
