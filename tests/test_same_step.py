"""`evsim run --same-step`: backward at the forward step, so that the two traces line up row for
row; without it backward runs on the cycle's own samples."""

import numpy as np
import pandas as pd
import pytest

from tests.conftest import REPO, invoke


def test_same_step_lines_the_two_traces_up_row_for_row(tmp_path):
    """ECE-15 (1 s samples) with the Focus (0.1 s): on their own grids backward has a tenth of
    forward's rows; with --same-step the two have the same times, row for row, and the same
    target speeds, and backward drives the distance it drove on its own grid (the schedule is
    linear between its samples); forward is unchanged."""
    config = REPO / "configs" / "focus.yaml"
    assert invoke("run", config, "--cycle", "ece15", "--out", tmp_path / "own").exit_code == 0
    assert invoke("run", config, "--cycle", "ece15", "--out", tmp_path / "same", "--same-step").exit_code == 0
    own = {m: pd.read_csv(tmp_path / "own" / f"{m}.csv") for m in ("backward", "forward")}
    same = {m: pd.read_csv(tmp_path / "same" / f"{m}.csv") for m in ("backward", "forward")}
    assert len(own["forward"]) == 10 * (len(own["backward"]) - 1) + 1
    assert np.array_equal(same["backward"]["time_s"], same["forward"]["time_s"])
    assert np.array_equal(same["backward"]["target_speed_mps"], same["forward"]["target_speed_mps"])
    assert same["forward"].equals(own["forward"])  # forward is as it was
    # the schedule is linear between its samples, so the finer steps' mean speeds give the same distance
    assert same["backward"]["distance_m"].iloc[-1] == pytest.approx(own["backward"]["distance_m"].iloc[-1], rel=1e-9)
