"""The README's quickstart is the set-up, and the config reference documents every field, current."""

from evcli.inputs.spec import flatten_spec
from tests.conftest import REPO


def test_quickstart_is_the_two_set_up_lines():
    text = (REPO / "README.md").read_text()
    assert "pip install -e . && evsim run configs/focus.yaml --cycle udds\n" in text
    assert "pip install -e '.[test]' && pytest\n" in text
    assert "pip install -e '.[test]' && pytest" in (REPO / ".ci" / "run").read_text()


def test_every_config_field_is_in_the_config_reference(focus):
    text = (REPO / "docs" / "config.md").read_text()
    missing = [path for path in flatten_spec(focus) if f"`{path}`" not in text]
    assert missing == []


def test_the_config_reference_is_current():
    """docs/config.md is what the spec models write (python -m evcli.inputs.config_reference)."""
    from evcli.inputs.config_reference import config_reference_markdown

    assert (REPO / "docs" / "config.md").read_text() == config_reference_markdown()
