"""A fit's files (``evsim fit``): fit.md, fit.json, fit_errors.png and the calibrated config,
``<config>-fitted.yaml``: the config's own text with each fitted value put in its place and
commented with where it came from."""

from __future__ import annotations

import datetime
import json
import math
import re

from tabulate import tabulate

from evcli import __version__
from evcli.inputs.resources import printable
from evcli.inputs.spec import read_yaml_text, spec_from_mapping
from evcli.outputs.run_report import json_number
from evcli.studies.fit import FitResult

FIT_SCHEMA = "evsim-fit/1"


def fit_files(result: FitResult, config_text: str, config_name: str, training_name: str, validation_name: str,
              plots: bool = True) -> dict[str, str | bytes]:  # fmt: skip
    """Every file of a fit's folder."""
    fitted_name = f"{config_name}-fitted.yaml"
    files: dict[str, str | bytes] = {}
    if plots:
        from evcli.outputs.figures import fit_figure

        files["fit_errors.png"] = fit_figure(_target_rows(result))
    files[fitted_name] = fitted_config(result, config_text, training_name, validation_name)
    files["fit.json"] = json.dumps(fit_document(result, training_name, validation_name), indent=2) + "\n"
    files["fit.md"] = fit_markdown(result, config_name, training_name, validation_name, fitted_name,
                                   "fit_errors.png" if plots else None)  # fmt: skip
    return files


def _target_rows(result: FitResult) -> list[dict]:
    rows = []
    for which in ("training", "validation"):
        targets = result.training if which == "training" else result.validation
        if not targets:
            continue
        before, after = result.errors_pct(which, "before"), result.errors_pct(which, "after")
        for i, t in enumerate(targets):
            rows.append({"set": which, "target": t.name, "method": t.method, "quantity": t.quantity, "value": t.value,
                         "weight": t.weight, "before": float(result.before[which][i]),
                         "after": float(result.after[which][i]), "error_before_pct": float(before[i]),
                         "error_after_pct": float(after[i])})  # fmt: skip
    return rows


def fit_document(result: FitResult, training_name: str, validation_name: str) -> dict:
    """fit.json: what was fitted, to what, and how well, before and after."""
    return {
        "schema": FIT_SCHEMA,
        "evsim_version": __version__,
        "trustworthy": result.trustworthy,
        "converged": result.converged,
        "message": result.message,
        "warnings": result.warnings,
        "training": training_name,
        "validation": validation_name,
        "free": [
            {
                "path": p.path,
                "low": json_number(p.low),
                "high": json_number(p.high),
                "start": p.start,
                "fitted": float(v),
                "std": json_number(s),
            }
            for p, v, s in zip(result.free, result.fitted, result.std, strict=True)
        ],
        "correlation": [[json_number(c) for c in row] for row in result.correlation],
        "rms_error_pct": {
            which: {when: json_number(result.rms_pct(which, when)) for when in ("before", "after")}
            for which in ("training", "validation")
        },
        "targets": [
            {k: json_number(v) if isinstance(v, float) else v for k, v in row.items()} for row in _target_rows(result)
        ],
        "folds": result.folds,
        "evaluations": {
            "count": result.evaluations,
            "batches": result.batches,
            "variants": result.variants,
            "seconds": result.seconds,
        },
    }


def _number(value: float, digits: int = 6) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.{digits}g}"


def fit_markdown(result: FitResult, config_name: str, training_name: str, validation_name: str, fitted_name: str,
                 figure: str | None) -> str:  # fmt: skip
    r = result
    quantities = sorted({t.quantity for t in r.training})
    lines = [
        f"# evsim fit: {printable(config_name)}",
        "",
        f"evsim {__version__}. Fitted to {printable(training_name)} ({len(r.training)} targets); validated on "
        f"{printable(validation_name)} ({len(r.validation)} targets).",
        "",
    ]
    if r.trustworthy:
        lines += ["**Converged**, every free parameter told apart by the data.", ""]
    else:
        lines += ["**Not a fit to trust as it is.**", ""]
        if not r.converged:
            lines += [f"- did not converge: {r.message} (what was found is written, marked)"]
        lines += [f"- {w}" for w in r.warnings] + [""]
    lines += [
        "## What was fitted",
        "",
        f"The objective: the sum of the squared weighted relative errors of the training targets "
        f"({', '.join(quantities)}): (model - target) / target, a speed band's relative to its drive's whole "
        f"measured energy; least squares within the bounds (scipy.optimize.least_squares, "
        f"trust-region reflective). Weights: {_weights_text(r)}. Uncertainty: the standard uncertainty from the "
        "Jacobian at the optimum, cov = s^2 (J^T J)^-1, s^2 the residuals' variance (sum of squares over m - n): "
        "a 68 % interval if the model's error were random and independent between targets.",
        "",
        tabulate(
            [
                (f"`{p.path}`", _number(p.low), _number(p.high), _number(p.start), _number(v), _number(s, 3))
                for p, v, s in zip(r.free, r.fitted, r.std, strict=True)
            ],
            headers=["parameter", "low", "high", "start", "fitted", "uncertainty (1 sigma)"],
            tablefmt="github",
            disable_numparse=True,
        ),
        "",
    ]
    if len(r.free) > 1:
        rows = [[f"`{p.path}`", *(_number(c, 3) for c in row)] for p, row in zip(r.free, r.correlation, strict=True)]
        lines += ["Correlations of the fitted values:", "",
                  tabulate(rows, headers=["", *(f"`{p.path}`" for p in r.free)], tablefmt="github",
                           disable_numparse=True), ""]  # fmt: skip
    lines += [
        "## How well",
        "",
        tabulate(
            [
                (
                    which,
                    f"{len(r.training if which == 'training' else r.validation)}",
                    _number(r.rms_pct(which, "before"), 3),
                    _number(r.rms_pct(which, "after"), 3),
                )
                for which in ("training", "validation")
            ],
            headers=["set", "targets", "RMS error before %", "RMS error after %"],
            tablefmt="github",
            disable_numparse=True,
        ),
        "",
        tabulate(
            [
                (
                    row["set"],
                    printable(row["target"]),
                    row["quantity"],
                    _number(row["value"], 5),
                    _number(row["weight"], 3),
                    f"{row['error_before_pct']:+.2f}",
                    f"{row['error_after_pct']:+.2f}",
                )
                for row in _target_rows(r)
            ],
            headers=["set", "target", "quantity", "target value", "weight", "error before %", "error after %"],
            tablefmt="github",
            disable_numparse=True,
        ),
        "",
    ]
    if r.folds:
        lines += ["## Cross-validation", "", f"{len(r.folds)} folds of the training targets, each fitted on the others "
                  "and its held-out targets' RMS error reported:", "",
                  tabulate([(f["fold"], ", ".join(f["held_out"]), *(_number(v) for v in f["fitted"]),
                             _number(f["held_out_rms_pct"], 3)) for f in r.folds],
                           headers=["fold", "held out", *(f"`{p.path}`" for p in r.free), "held-out RMS %"],
                           tablefmt="github", disable_numparse=True), ""]  # fmt: skip
    lines += [
        f"The calibrated config: `{fitted_name}`. Model evaluations: {r.evaluations} (each the point and a step "
        f"along each parameter: {r.batches} engine batches, {r.variants} vehicle-cycles in all), {r.seconds:.1f} s.",
        "",
    ]
    if figure:
        lines += [f"![Each target's error before and after the fit, training and validation]({figure})", ""]
    return "\n".join(lines)


def _weights_text(r: FitResult) -> str:
    weights = {t.weight for t in r.training}
    return f"{weights.pop():g} for every target" if len(weights) == 1 else "as the targets table gives them"


_FIELD_LINE = re.compile(r"^(?P<indent>\s+)(?P<name>[A-Za-z_][A-Za-z0-9_]*):(?P<value>[^#\n]*)(?P<comment>#.*)?$")


def fitted_config(result: FitResult, config_text: str, training_name: str, validation_name: str) -> str:
    """The config's own text with each fitted value in its field's line (added under its section
    where the config left it at its default), commented with where it came from; read back, it
    is the fitted spec (checked)."""
    today = datetime.date.today().isoformat()
    note = f"fitted to {training_name}, validated on {validation_name}, {today}, evsim {__version__}"
    lines = config_text.splitlines()
    header = [f"# Calibrated by evsim fit ({note}); every fitted value is commented so."]
    lines = [f"name: {result.spec.name} (calibrated)" if line.startswith("name:") else line for line in lines]
    for parameter, value in zip(result.free, result.fitted, strict=True):
        section, name = parameter.path.split(".", 1)
        lines = _set_field(lines, section, name, f"{float(value):.6g}", f"# {note}")
    text = "\n".join(header + lines) + "\n"
    fitted = spec_from_mapping(read_yaml_text(text, "the fitted config"), "the fitted config")
    if fitted.name != f"{result.spec.name} (calibrated)":
        raise AssertionError(f"the fitted config is named {fitted.name!r}")
    for parameter, value in zip(result.free, result.fitted, strict=True):
        section, name = parameter.path.split(".", 1)
        written = float(getattr(getattr(fitted, section), name))
        if not math.isclose(written, float(value), rel_tol=1e-5, abs_tol=1e-12):
            raise AssertionError(f"the fitted config holds {parameter.path} = {written}, not {value}")
    return text


def _set_field(lines: list[str], section: str, name: str, value: str, comment: str) -> list[str]:
    start = next((i for i, line in enumerate(lines) if re.match(rf"^{re.escape(section)}:\s*(#.*)?$", line)), None)
    if start is None:
        return [*lines, f"{section}:", f"  {name}: {value}  {comment}"]
    end = next((i for i in range(start + 1, len(lines)) if lines[i] and not lines[i][0].isspace()
                and not lines[i].lstrip().startswith("#")), len(lines))  # fmt: skip
    for i in range(start + 1, end):
        match = _FIELD_LINE.match(lines[i])
        if match and match.group("name") == name:
            lines = list(lines)
            lines[i] = f"{match.group('indent')}{name}: {value}  {comment}"
            return lines
    indent = next((m.group("indent") for i in range(start + 1, end) if (m := _FIELD_LINE.match(lines[i]))), "  ")
    last = max((i for i in range(start + 1, end) if lines[i].strip()), default=start)
    return [*lines[: last + 1], f"{indent}{name}: {value}  {comment}", *lines[last + 1 :]]
