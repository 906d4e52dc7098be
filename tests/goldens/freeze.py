"""Freeze today's results as goldens: the Focus on UDDS, US06 and a hilly cycle, both methods.

Written once, before the engine was rewritten around one step rule (issue 11), and kept so that
any later change of the numbers is a decision, not an accident: ``tests/test_goldens.py`` holds
the current engines to these files (rtol 1e-9). Every trace column is stored at every 10th row of
the forward grid (0.1 s) and every row of the backward grid (the cycle's 1 s), and every summary
figure in full. Run from the repository root: ``python tests/goldens/freeze.py``.

Changed once since, on purpose: in the forward traces, the values of the rows where a vehicle is
held by its brakes at a standstill (it now shows no acceleration, no road load and no request,
issue 13) were replaced by the new ones, and only those; every summary figure and every other
trace value is still the one frozen before the rewrite.

They were frozen with the Focus driven by its PID alone (the paper's eq. (1)); the config has
since added the feed-forward (issue 17), and the goldens keep the paper's driver
(``tests.conftest.focus_run_for_golden``), so that they still hold the engines to the same runs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import load_spec
from tests.conftest import FOCUS_YAML, focus_run_for_golden, hilly_cycle

HERE = Path(__file__).resolve().parent
CYCLES = ("udds", "us06", "hilly")
METHODS = ("backward", "forward")
ROW_STRIDE = {"backward": 1, "forward": 10}


def golden_cycle(name: str):
    return hilly_cycle() if name == "hilly" else resolve_cycle(name)


def main() -> None:
    focus = load_spec(FOCUS_YAML)
    for name in CYCLES:
        for method in METHODS:
            summary, trace = focus_run_for_golden(focus, golden_cycle(name), method)
            stride = ROW_STRIDE[method]
            np.savez_compressed(HERE / f"focus-{name}-{method}.npz", **{k: v[::stride] for k, v in trace.items()})
            (HERE / f"focus-{name}-{method}.json").write_text(json.dumps(summary, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
