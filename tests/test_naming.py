"""Every numeric config field and every trace column carries its unit in its name."""

import re
from typing import get_args, get_origin

from pydantic import BaseModel

from evcli.engine.trace import TRACE_COLUMNS
from evcli.inputs.spec import KINDS, VehicleSpec

UNIT_SUFFIX = re.compile(
    r"_(kg|m|m2|s|kmh|rpm|ah|mps|mps2|n|nm|w|kw|kwh|v|a|ohm|pct|frac|rad_s|kg_m2|kg_m3|w_per_nm2|w_per_rad_s|"
    r"w_per_rad3_s3|per_mps|per_m|s_per_m|c|w_per_k|j_per_k|per_k|per_mps2|per_m2|per_frac2)$"
)
DIMENSIONLESS = re.compile(r"_(coefficient|ratio|scale|cop|pu)$")  # pu: per unit of a base (a rated motor's P_max)


def _numeric_fields(model: type[BaseModel], prefix=""):
    """Every numeric field (a number, or a table of numbers) of a model, every kind of each
    section that comes in kinds."""
    for name, field in model.model_fields.items():
        annotation = field.annotation
        optional = [a for a in get_args(annotation) if a is not type(None)]
        if len(optional) == 1 and isinstance(optional[0], type) and issubclass(optional[0], BaseModel):
            annotation = optional[0]  # an optional section (hvac): its fields
        if name in KINDS and not prefix:
            for member in KINDS[name].values():
                yield from _numeric_fields(member, f"{name}.")
        elif isinstance(annotation, type) and issubclass(annotation, BaseModel):
            yield from _numeric_fields(annotation, f"{prefix}{name}.")
        elif annotation in (float, int) or get_origin(annotation) is list:
            yield f"{prefix}{name}"


def test_every_numeric_config_field_has_a_unit_suffix():
    fields = list(_numeric_fields(VehicleSpec))
    assert len(fields) > 35 and "motor.loss_w" in fields
    bad = [f for f in fields if not (UNIT_SUFFIX.search(f) or DIMENSIONLESS.search(f))]
    assert bad == []


def test_every_trace_column_has_a_unit_suffix():
    bad = [c for c in TRACE_COLUMNS if not UNIT_SUFFIX.search(c)]
    assert bad == []


def test_every_config_field_has_a_description():
    def walk(model):
        for name, field in model.model_fields.items():
            annotation = field.annotation
            if model is VehicleSpec and name in KINDS:
                for member in KINDS[name].values():
                    yield from walk(member)
            elif isinstance(annotation, type) and issubclass(annotation, BaseModel):
                yield from walk(annotation)
            elif name != "kind":
                yield name, field.description

    assert [name for name, description in walk(VehicleSpec) if not description] == []
