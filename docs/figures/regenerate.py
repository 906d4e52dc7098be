"""The figures docs/figures.md shows, drawn by the code as it is: the Focus on UDDS (the eight
figures of `evsim run configs/focus.yaml --cycle udds`), every bundled config over UDDS, NEDC and
WLTP (`evsim batch configs/*.yaml`, drawn from the results baseline tests/baselines/batch.json,
which the CI gate holds equal to that batch) and the sweep of docs/figures.md.

    python docs/figures/regenerate.py          # rewrites the PNGs in docs/figures/

tests/test_doc_figures.py draws them again and fails when a committed one differs (a change of
the model, the figures or matplotlib: run this and commit them). driver_step.png is
benchmarks/driver_step.py's.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

SWEEP_VARY = ("body.mass_kg=1400:2000:7", "road_load.drag_coefficient=0.22:0.32:3")


def doc_figures() -> dict[str, bytes]:
    """name in docs/figures/ -> the PNG the code draws for it now."""
    import tempfile

    from evcli.cli import run_cli
    from evcli.outputs.figures import batch_figure

    focus = str(REPO / "configs" / "focus.yaml")
    with tempfile.TemporaryDirectory() as scratch:
        run, sweep = Path(scratch) / "run", Path(scratch) / "sweep"
        if run_cli(["run", focus, "--cycle", "udds", "--out", str(run), "--quiet"]) != 0:
            raise SystemExit("evsim run failed")
        varies = [word for vary in SWEEP_VARY for word in ("--vary", vary)]
        if run_cli(["sweep", focus, "--cycle", "udds", *varies, "--out", str(sweep), "--quiet"]) != 0:
            raise SystemExit("evsim sweep failed")
        drawn = {png.name: png.read_bytes() for png in sorted(run.glob("*.png"))}
        drawn["sweep_body_mass_kg.png"] = (sweep / "sweep_body_mass_kg.png").read_bytes()
    baseline = json.loads((REPO / "tests" / "baselines" / "batch.json").read_text())
    drawn["batch_consumption.png"] = batch_figure(baseline["runs"])
    return drawn


def main() -> None:
    for name, png in doc_figures().items():
        (REPO / "docs" / "figures" / name).write_bytes(png)
        print(f"wrote docs/figures/{name}")


if __name__ == "__main__":
    main()
