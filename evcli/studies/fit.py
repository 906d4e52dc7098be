"""Calibration (``evsim fit``): the free parameters of a config that make the model match
measurements, with their uncertainty, and how well they carry to data the fit did not see.

- **Targets**: a measured drive's terminal energy (the cycle's ``measured_energy_j``, the log's
  own integral), or a published cycle figure (a summary quantity of a method over a cycle, e.g.
  UDDS ``wall_consumption_wh_per_mi`` 214.4), or a drive's energy in one speed band. Each
  target's residual is its weight times its relative error, (model - target) / target (a band's
  relative to its drive's whole energy); the objective is the sum of their squares. A target may
  be a figure of another vehicle than the fit's, sharing its free parameters.
- **The model** is evaluated as a sweep is (``engine.assembly`` columns, one engine call for
  every variant on a cycle): the variants of one Jacobian, the point and a step along each free
  parameter, are one batch per cycle. The point's values are kept, so that the fit's own call
  at the point costs nothing more.
- **Least squares with bounds**: scipy.optimize.least_squares, trust-region reflective (``trf``,
  the method for bounds), the parameters scaled by their ranges. Uncertainty from the Jacobian at
  the optimum: cov = s^2 (J^T J)^-1, s^2 the residuals' variance (sum of squares over m - n),
  as scipy's curve_fit gives it with absolute_sigma false; the parameters' correlations from it.
  Parameters the data cannot tell apart (|correlation| > CORRELATED, or a singular value of the
  range-scaled Jacobian below FLAT times the largest) are named.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from evcli import units
from evcli.engine.assembly import driver_records, spec_columns, spec_kinds, vehicle_records
from evcli.engine.simulation import DEFAULT_EXECUTOR, cycle_grid, simulate
from evcli.errors import ConfigError, SweepError
from evcli.inputs.cycles import DriveCycle
from evcli.inputs.spec import VehicleSpec
from evcli.studies.measured import SPEED_BANDS_KMH, band_energies_kwh, band_of_intervals, simulated_running_j
from evcli.studies.sweep import parse_vary

CORRELATED = 0.95  # above this, two parameters are not told apart by the data
FLAT = 1e-6  # a singular value this small against the largest: a direction the data does not see
STEP_FRAC = 1e-6  # the finite-difference step, a fraction of the parameter's range (or of its value)
MAX_EVALUATIONS = 100  # least squares' function evaluations before it is called unconverged
DRIVE_QUANTITY = "net_terminal_energy_kwh"  # what a measured drive's energy is compared with
BAND_PREFIX = "terminal_energy_kwh:"  # a drive's terminal energy in one speed band (studies.measured)
OBJECTIVES = ("energy", "bands")


@dataclass(frozen=True)
class FreeParameter:
    """A spec path the fit may move, within [low, high], from the config's value."""

    path: str
    low: float
    high: float
    start: float


@dataclass(frozen=True)
class Target:
    """A figure the model should reproduce: ``quantity`` of the summary of ``method`` over
    ``cycle``, against ``value``; ``name`` for the tables, ``weight`` on its relative error."""

    name: str
    cycle: DriveCycle
    method: str
    quantity: str  # a summary key, or BAND_PREFIX + a speed band's name (a drive's energy in that band)
    value: float
    weight: float = 1.0
    scale: float | None = None  # what the error is relative to (None: the value itself)
    spec: VehicleSpec | None = None  # the vehicle it is a figure of (None: the fit's)

    @property
    def relative_to(self) -> float:
        return self.value if self.scale is None else self.scale


@dataclass
class FitResult:
    """What a fit found: the fitted values and their uncertainty, each target before and after."""

    spec: VehicleSpec  # the config with the fitted values
    free: list[FreeParameter]
    fitted: np.ndarray
    std: np.ndarray  # nan where the data cannot tell
    correlation: np.ndarray
    training: list[Target]
    validation: list[Target]
    before: dict[str, np.ndarray]  # "training"/"validation" -> model values at the start
    after: dict[str, np.ndarray]
    converged: bool
    message: str
    warnings: list[str]
    batches: int
    variants: int
    seconds: float
    evaluations: int = 0  # least squares' evaluations of the residuals (each with its Jacobian, one batch)
    folds: list[dict] = field(default_factory=list)

    def errors_pct(self, which: str, when: str) -> np.ndarray:
        """The relative errors [%] of the ``which`` set's targets, ``when`` "before" or "after"."""
        targets = self.training if which == "training" else self.validation
        if not targets:
            return np.empty(0)
        values = (self.before if when == "before" else self.after)[which]
        goal = np.array([t.value for t in targets])
        return (values - goal) / np.array([t.relative_to for t in targets]) * units.PCT_PER_FRAC

    def rms_pct(self, which: str, when: str) -> float:
        errors = self.errors_pct(which, when)
        return float(np.sqrt(np.mean(errors**2))) if errors.size else math.nan

    @property
    def trustworthy(self) -> bool:
        return self.converged and not self.warnings

    def to_pandas(self):
        """The free parameters: start, bounds, fitted value and its standard uncertainty."""
        import pandas as pd

        return pd.DataFrame(
            {
                "low": [p.low for p in self.free],
                "high": [p.high for p in self.free],
                "start": [p.start for p in self.free],
                "fitted": self.fitted,
                "std": self.std,
            },
            index=pd.Index([p.path for p in self.free], name="path"),
        )


def parse_free(text: str, spec: VehicleSpec) -> FreeParameter:
    """``PATH`` or ``PATH=LOW:HIGH``: a numeric spec field (as ``evsim sweep --vary`` takes it),
    its bounds within the field's own (default: the field's own, or unbounded), around the
    config's value."""
    path, sep, bounds = text.partition("=")
    path = path.strip()
    start = float(spec_columns([spec]).get(path, [np.nan])[0]) if _is_number_field(path, spec) else math.nan
    low_text, colon, high_text = bounds.partition(":")
    if sep and not colon:
        raise ConfigError(f"--free {text}: expected PATH or PATH=LOW:HIGH")
    try:  # the path and the bounds' values, as a sweep's --vary checks them
        checked = parse_vary(f"{path}={low_text},{high_text}" if sep else f"{path}={start}", spec, "--free")
    except SweepError as exc:
        raise ConfigError(f"--free {text}: {str(exc).split(': ', 1)[1]}") from None
    low, high = (float(checked.values[0]), float(checked.values[1])) if sep else _field_bounds(spec, path)
    if path == "simulation.time_step_s":
        raise ConfigError(f"--free {text}: the time step is how the model is run, not a parameter of the car")
    if not low < high:
        raise ConfigError(f"--free {text}: the bounds must have LOW < HIGH (got {low:g}:{high:g})")
    if not low <= start <= high:
        raise ConfigError(f"--free {text}: the config's value {start:g} is outside the bounds; the fit starts there")
    return FreeParameter(path, low, high, start)


def _is_number_field(path: str, spec: VehicleSpec) -> bool:
    column = spec_columns([spec]).get(path)
    return column is not None and column.dtype != bool and column.ndim == 1


def _field_bounds(spec: VehicleSpec, path: str) -> tuple[float, float]:
    """The field's own bounds (pydantic's ge/gt/le/lt; an open bound just inside it)."""
    section, name = path.split(".", 1)
    info = type(getattr(spec, section)).model_fields[name]
    low, high = -math.inf, math.inf
    for constraint in info.metadata:
        for attribute, side in (("ge", "low"), ("gt", "low"), ("le", "high"), ("lt", "high")):
            bound = getattr(constraint, attribute, None)
            if bound is None:
                continue
            bound = float(bound)
            if attribute in ("gt", "lt"):
                bound = math.nextafter(bound, math.inf if attribute == "gt" else -math.inf)
            if side == "low":
                low = max(low, bound)
            else:
                high = min(high, bound)
    return low, high


def drive_targets(cycles: list[DriveCycle], method: str, objective: str = "energy",
                  spec: VehicleSpec | None = None) -> list[Target]:  # fmt: skip
    """Each measured drive's terminal energy as a target (weight 1); with ``objective`` "bands",
    its energy in each speed band it has time in instead, each error relative to the drive's
    whole energy (a band's own may be near zero, or negative where it regenerates). ``spec``: the
    vehicle they are drives of, if not the fit's."""
    if objective not in OBJECTIVES:
        raise ConfigError(f"objective {objective!r}: expected one of {', '.join(OBJECTIVES)}")
    targets = []
    for cycle in cycles:
        measured = cycle.measured or {}
        if "measured_energy_j" not in measured:
            raise ConfigError(f"{cycle.name}: no measured terminal energy (a vehicle log's voltage and current); "
                              "it cannot be a fit's target")  # fmt: skip
        energy_j = measured["measured_energy_j"]
        value = float(energy_j[-1] - energy_j[0]) / units.J_PER_KWH
        if not value > 0.0:
            raise ConfigError(f"{cycle.name}: the measured terminal energy is {value:.4g} kWh; a fit compares "
                              "relative errors, so a drive must use energy")  # fmt: skip
        if objective == "energy":
            targets.append(Target(cycle.name, cycle, method, DRIVE_QUANTITY, value, spec=spec))
            continue
        time_in = band_times_s(cycle)
        for band, energy_kwh in band_energies_kwh(cycle, energy_j - energy_j[0]).items():
            if time_in[band] > 0.0:
                targets.append(Target(f"{cycle.name} {band}", cycle, method, BAND_PREFIX + band, energy_kwh,
                                      scale=value, spec=spec))  # fmt: skip
    return targets


def band_times_s(cycle: DriveCycle) -> dict[str, float]:
    band = band_of_intervals(cycle.speed_mps * units.KMH_PER_MPS)
    interval_s = np.diff(cycle.time_s)
    return {name: float(interval_s[band == b].sum()) for b, (name, _) in enumerate(SPEED_BANDS_KMH)}


class Model:
    """The targets' model values for rows of free-parameter values, a batch per vehicle, cycle and
    method. A target is of the fit's vehicle, or of its own (``Target.spec``: a fit over several
    vehicles that share the free parameters, a default model's constants, say)."""

    def __init__(self, spec: VehicleSpec, free: list[FreeParameter], executor: str = DEFAULT_EXECUTOR):
        self.spec, self.free, self.executor = spec, free, executor
        self.batches = self.variants = 0

    def values(self, rows: np.ndarray, targets: list[Target]) -> np.ndarray:
        """(variants, targets) model values for ``rows`` (variants, free parameters)."""
        count = rows.shape[0]
        out = np.empty((count, len(targets)))
        vehicles: dict[int, tuple] = {}
        groups: dict[tuple[int, int, str], list[int]] = {}
        for i, target in enumerate(targets):
            spec = target.spec or self.spec
            if id(spec) not in vehicles:
                vehicles[id(spec)] = (spec, *self._records(spec, rows))
            groups.setdefault((id(spec), id(target.cycle), target.method), []).append(i)
        for (spec_id, _, method), members in groups.items():
            spec, vehicle, driver = vehicles[spec_id]
            cycle = targets[members[0]].cycle
            grid = cycle_grid(method, cycle, spec.simulation.time_step_s)
            by_band = any(targets[i].quantity.startswith(BAND_PREFIX) for i in members)
            result = simulate(method, vehicle, driver, grid, keep_traces=by_band, executor=self.executor)
            bands = [band_energies_kwh(cycle, simulated_running_j(cycle, result.trace_of(j)))
                     for j in range(count)] if by_band else []  # fmt: skip
            for i in members:
                quantity = targets[i].quantity
                if quantity.startswith(BAND_PREFIX):
                    out[:, i] = [b[quantity.removeprefix(BAND_PREFIX)] for b in bands]
                else:
                    out[:, i] = result.summary[quantity]
            self.batches += 1
            self.variants += count
        return out

    def _records(self, spec: VehicleSpec, rows: np.ndarray) -> tuple:
        """(vehicle, driver) records of ``spec`` with the free parameters of each row."""
        columns = {k: np.repeat(v, rows.shape[0], axis=0) for k, v in spec_columns([spec]).items()}
        for j, parameter in enumerate(self.free):
            if parameter.path not in columns:
                raise ConfigError(f"--free {parameter.path}: {spec.name} has no such field")
            columns[parameter.path] = rows[:, j].copy()
        kinds = spec_kinds(spec)
        vehicle = vehicle_records(columns, kinds)
        return vehicle, driver_records(columns, kinds, vehicle)


def check_targets(model: Model, targets: list[Target]) -> None:
    """Every target is a figure the config produces: a known summary quantity, and defined at the
    start (a wall figure needs a charger); all evaluated in one batch a cycle."""
    start = np.array([[p.start for p in model.free]])
    try:
        values = model.values(start, targets)[0]
    except KeyError as exc:
        unknown = next(t for t in targets if t.quantity == exc.args[0])
        raise ConfigError(f"target {unknown.name}: {unknown.quantity!r} is not a figure evsim reports "
                          "(see a run's summary.json)") from None  # fmt: skip
    for target, value in zip(targets, values, strict=True):
        if not math.isfinite(value):
            raise ConfigError(f"target {target.name}: the config gives no {target.quantity} (undefined: a wall figure "
                              "needs the config's charger)")  # fmt: skip


def residuals(values: np.ndarray, targets: list[Target]) -> np.ndarray:
    """Each target's weighted relative error, (model - target) / what it is relative to (the
    target itself, or a band's drive's whole energy); values: the model's, (..., targets)."""
    goal = np.array([t.value for t in targets])
    relative_to = np.array([t.relative_to for t in targets])
    weight = np.array([t.weight for t in targets])
    return weight * (values - goal) / relative_to


def fit(spec: VehicleSpec, free: list[FreeParameter], training: list[Target], validation: list[Target] = (),
        executor: str = DEFAULT_EXECUTOR) -> FitResult:  # fmt: skip
    """Least squares over ``training`` within the bounds; the result holds both sets before and after."""
    from scipy.optimize import least_squares  # imported here: only a fit pays for it

    validation = list(validation)
    _check_sets(free, training, validation)
    model = Model(spec, free, executor)
    check_targets(model, training + validation)
    low, high = np.array([p.low for p in free]), np.array([p.high for p in free])
    x0 = np.array([p.start for p in free])
    steps = STEP_FRAC * np.where(np.isfinite(high - low), high - low, np.maximum(np.abs(x0), 1.0))
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def at(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The training residuals at x and their Jacobian along each parameter (forward
        differences), from one batch of the point and a step along each parameter."""
        key = x.tobytes()
        if key not in cache:
            h = np.where(x + steps <= high, steps, -steps)  # a step inward at the upper bound
            r = residuals(model.values(np.vstack([x, x + np.diag(h)]), training), training)
            cache.clear()
            cache[key] = (r[0], ((r[1:] - r[0]) / h[:, None]).T)
        return cache[key]

    started = time.perf_counter()
    scale = np.where(np.isfinite(high - low), high - low, np.maximum(np.abs(x0), 1.0))
    solution = least_squares(lambda x: at(x)[0], x0, jac=lambda x: at(x)[1], bounds=(low, high), method="trf",
                             x_scale=scale, max_nfev=MAX_EVALUATIONS)  # fmt: skip
    span = np.where(np.isfinite(high - low), high - low, np.maximum(np.abs(solution.x), 1.0))
    x = np.where(np.abs(solution.x - low) <= 1e-9 * span, low, solution.x)  # a value at its bound is the bound
    x = np.where(np.abs(x - high) <= 1e-9 * span, high, x)
    r, jacobian = at(x)
    std, correlation, warnings = uncertainty(free, x, r, jacobian)
    warnings += at_bounds(free, x)
    before = {"training": model.values(x0[None, :], training)[0]}
    after = {"training": model.values(x[None, :], training)[0]}
    if validation:
        before["validation"] = model.values(x0[None, :], validation)[0]
        after["validation"] = model.values(x[None, :], validation)[0]
    fitted_spec = spec.with_values({p.path: float(v) for p, v in zip(free, x, strict=True)})
    return FitResult(
        spec=fitted_spec, free=free, fitted=x, std=std, correlation=correlation, training=training,
        validation=validation, before=before, after=after, converged=bool(solution.status > 0),
        message=str(solution.message), warnings=warnings, batches=model.batches, variants=model.variants,
        seconds=time.perf_counter() - started, evaluations=int(solution.nfev),
    )  # fmt: skip


def _check_sets(free: list[FreeParameter], training: list[Target], validation: list[Target]) -> None:
    if not free:
        raise ConfigError("a fit needs at least one --free parameter")
    paths = [p.path for p in free]
    repeated = sorted({p for p in paths if paths.count(p) > 1})
    if repeated:
        raise ConfigError(f"--free {repeated[0]}: given more than once")
    if len(training) < len(free):
        raise ConfigError(f"{len(training)} target(s) for {len(free)} free parameter(s): the fit is underdetermined; "
                          "give at least as many targets as free parameters")  # fmt: skip
    seen = {(t.cycle.content_hash(), id(t.spec)): t.name for t in training}
    for target in validation:
        key = (target.cycle.content_hash(), id(target.spec))
        if key in seen and any(t.quantity == target.quantity for t in training):
            raise ConfigError(f"validation target {target.name} is also a training target ({seen[key]}): a "
                              "validation set must be data the fit did not see")  # fmt: skip


def at_bounds(free: list[FreeParameter], x: np.ndarray) -> list[str]:
    """A parameter the fit left at a bound: the data would take it further, and its uncertainty
    (a linearisation at an interior optimum) does not hold there."""
    warnings = []
    for p, value in zip(free, x, strict=True):
        span = p.high - p.low if math.isfinite(p.high - p.low) else max(abs(value), 1.0)
        for bound, side in ((p.low, "lower"), (p.high, "upper")):
            if math.isfinite(bound) and abs(value - bound) <= 1e-6 * span:
                warnings.append(f"{p.path} ended at its {side} bound {bound:g}: the data would take it further, and "
                                "its uncertainty does not hold there; widen the bound if the physics allows, or fix "
                                "it")  # fmt: skip
    return warnings


def uncertainty(free, x, r, jacobian) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(standard uncertainty of each fitted value, their correlations, warnings): cov = s^2
    (J^T J)^-1 with s^2 = |r|^2 / (m - n); the directions the data does not see named."""
    m, n = jacobian.shape
    warnings = []
    scale = np.array([p.high - p.low if math.isfinite(p.high - p.low) else max(abs(v), 1.0)
                      for p, v in zip(free, x, strict=True)])  # fmt: skip
    scaled = jacobian * scale
    singular = np.linalg.svd(scaled, compute_uv=False)
    for j, p in enumerate(free):
        if not np.any(jacobian[:, j]):
            warnings.append(f"{p.path}: the targets do not depend on it at all; leave it out of --free")
    flat = singular[-1] <= FLAT * singular[0] if singular[0] > 0 else True
    s2 = float(r @ r) / (m - n) if m > n else math.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = np.linalg.pinv(scaled.T @ scaled)
        cov = s2 * inverse * np.outer(scale, scale)
        std = np.sqrt(np.diag(cov))
        correlation = cov / np.outer(std, std)
    if flat:
        _, _, vt = np.linalg.svd(scaled)
        direction = vt[-1]
        involved = [free[j].path for j in np.argsort(-np.abs(direction)) if abs(direction[j]) > 0.2]
        warnings.append(f"the data cannot tell {' and '.join(involved)} apart (they trade off exactly along one "
                        "direction): fix all but one of them")  # fmt: skip
        std = np.full(n, math.nan)
        correlation = np.full((n, n), math.nan)
    else:
        for i in range(n):
            for j in range(i + 1, n):
                if abs(correlation[i, j]) > CORRELATED:
                    warnings.append(f"{free[i].path} and {free[j].path} are correlated {correlation[i, j]:+.3f}: the "
                                    "data hardly tells them apart; fix one of them")  # fmt: skip
    if m == n:
        std = np.full(n, math.nan)
    return std, correlation, warnings


def cross_validate(spec: VehicleSpec, free: list[FreeParameter], targets: list[Target], folds: int,
                   executor: str = DEFAULT_EXECUTOR) -> list[dict]:  # fmt: skip
    """K-fold cross-validation: the targets dealt into ``folds`` folds in turn (target i to fold
    i mod K); each fold's targets held out, the rest fitted; its fitted values and the held-out
    targets' RMS error [%]."""
    if not 2 <= folds <= len(targets):
        raise ConfigError(f"--folds {folds}: expected 2 to {len(targets)} (the number of training targets)")
    out = []
    for k in range(folds):
        held = [t for i, t in enumerate(targets) if i % folds == k]
        kept = [t for i, t in enumerate(targets) if i % folds != k]
        result = fit(spec, free, kept, held, executor)
        out.append({"fold": k + 1, "held_out": [t.name for t in held], "fitted": [float(v) for v in result.fitted],
                    "held_out_rms_pct": result.rms_pct("validation", "after"),
                    "converged": result.converged})  # fmt: skip
    return out


def published_targets(rows: list[dict], resolve, where: str) -> list[Target]:
    """Targets of a published figure each: rows of cycle, method, quantity, value (and weight),
    as a --targets file gives them; ``resolve`` finds a cycle by name or path."""
    targets = []
    for i, row in enumerate(rows, start=1):
        missing = [key for key in ("cycle", "method", "quantity", "value") if row.get(key) in (None, "")]
        if missing:
            raise ConfigError(f"{where}: target {i}: missing {', '.join(missing)} (expected cycle, method, quantity, "
                              "value, optional weight)")  # fmt: skip
        method = str(row["method"]).strip()
        if method not in ("backward", "forward"):
            raise ConfigError(f"{where}: target {i}: method {method!r}: expected backward or forward")
        try:
            value, weight = float(row["value"]), float(row.get("weight") or 1.0)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: target {i}: value and weight must be numbers") from None
        if not (math.isfinite(value) and value > 0 and math.isfinite(weight) and weight > 0):
            raise ConfigError(f"{where}: target {i}: value {value:g} and weight {weight:g} must be positive")
        cycle = resolve(str(row["cycle"]).strip())
        quantity = str(row["quantity"]).strip()
        targets.append(Target(f"{cycle.name} {method} {quantity}", cycle, method, quantity, value, weight))
    return targets
