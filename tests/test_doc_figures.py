"""The figures in docs/figures/ are what the code draws now (docs/figures/regenerate.py), and the
check sees a stale one."""

from __future__ import annotations

import importlib.util

from tests.conftest import REPO

FIGURES = REPO / "docs" / "figures"


def _regenerate_module():
    spec = importlib.util.spec_from_file_location("regenerate", FIGURES / "regenerate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def stale_figures(committed: dict[str, bytes], drawn: dict[str, bytes]) -> list[str]:
    """The names whose committed PNG is missing or differs from the one drawn."""
    return sorted(name for name, png in drawn.items() if committed.get(name) != png)


def test_the_docs_figures_are_what_the_code_draws():
    """Byte for byte (the drawing is repeatable: test_plots); a change of the model, the figures or
    matplotlib shows here: run python docs/figures/regenerate.py and commit the PNGs."""
    drawn = _regenerate_module().doc_figures()
    committed = {name: (FIGURES / name).read_bytes() for name in drawn if (FIGURES / name).exists()}
    assert len(drawn) == 10  # the eight figures of a run, the batch figure and the sweep figure
    assert stale_figures(committed, drawn) == []


def test_the_check_sees_a_stale_figure():
    """A committed figure of another run (the speed figure in the place of the SOC figure) or
    one missing is reported by name; the rest are not."""
    drawn = {name: (FIGURES / name).read_bytes() for name in ("speed.png", "soc.png", "energy.png")}
    stale = {**drawn, "soc.png": drawn["speed.png"]}
    del stale["energy.png"]
    assert stale_figures(stale, drawn) == ["energy.png", "soc.png"]
