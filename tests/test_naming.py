"""Every numeric config field and every trace column carries its unit in its name."""

import re

from pydantic import BaseModel

from evcli.engine.trace import TRACE_COLUMNS
from evcli.inputs.spec import VehicleSpec

UNIT_SUFFIX = re.compile(
    r"_(kg|m|m2|s|kmh|mps|mps2|n|nm|w|kw|kwh|v|a|ohm|pct|frac|rad_s|kg_m2|kg_m3|w_per_nm2|w_per_rad_s|"
    r"w_per_rad3_s3|per_mps|per_m|s_per_m)$"
)
DIMENSIONLESS = re.compile(r"_(coefficient|ratio)$")


def _numeric_fields(model: type[BaseModel], prefix=""):
    for name, field in model.model_fields.items():
        annotation = field.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            yield from _numeric_fields(annotation, f"{prefix}{name}.")
        elif annotation in (float, int):
            yield f"{prefix}{name}"


def test_every_numeric_config_field_has_a_unit_suffix():
    fields = list(_numeric_fields(VehicleSpec))
    assert len(fields) > 30
    bad = [f for f in fields if not (UNIT_SUFFIX.search(f) or DIMENSIONLESS.search(f))]
    assert bad == []


def test_every_trace_column_has_a_unit_suffix():
    bad = [c for c in TRACE_COLUMNS if not UNIT_SUFFIX.search(c)]
    assert bad == []


def test_every_config_field_has_a_description():
    def walk(model):
        for name, field in model.model_fields.items():
            annotation = field.annotation
            if isinstance(annotation, type) and issubclass(annotation, BaseModel):
                yield from walk(annotation)
            elif name != "kind":
                yield name, field.description

    assert [name for name, description in walk(VehicleSpec) if not description] == []
