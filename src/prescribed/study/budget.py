"""What a job will take, estimated before anything is allocated: memory and disk.

One model for every command. A run keeps its recorded trajectory in memory
(:func:`~prescribed.sim.simulate.trajectory_bytes`) and writes it out as
``trajectory.csv`` (up to :data:`CSV_NUMBER_BYTES` characters per number) and
``result.npz`` (the arrays, uncompressed); writing streams, so it adds only
one chunk of :data:`~prescribed.sim.result.CSV_CHUNK_ROWS` rows. ``compare``
keeps every controller's run for its overlay figures; a sweep keeps one chunk
of metrics and the ``trajectories`` it was asked for.

The budgets (``--max-memory``, ``--max-output``, in GB) default to
:data:`DEFAULT_MAX_MEMORY_GB` and :data:`DEFAULT_MAX_OUTPUT_GB`; a job above
either is refused with the estimate and the option that raises it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..model.plant import PlantModel
from ..sim.kernel import RECORD_WIDTH
from ..sim.metrics import METRIC_NAMES
from ..sim.result import CSV_CHUNK_ROWS, QUATERNION_COLUMNS, ROTOR_COLUMNS, TRAJECTORY_COLUMNS
from ..sim.simulate import step_count, trajectory_bytes

DEFAULT_MAX_MEMORY_GB = 4.0
DEFAULT_MAX_OUTPUT_GB = 2.0
#: The most characters one number takes in trajectory.csv (round-trip precision, sign,
#: exponent and separator: "-1.2345678901234567e-300,").
CSV_NUMBER_BYTES = 25
#: Bytes of one run's row in a sweep's table (about 30 numbers and a status string), held
#: twice while runs.parquet is assembled from its chunks.
SWEEP_ROW_BYTES = 32 * 8 + 128


class BudgetError(ValueError):
    """A job above its memory or disk budget (the message gives the figure and the fix)."""


@dataclass(frozen=True)
class Estimate:
    """Bytes a job needs: ``memory`` resident beyond the process itself, ``output`` on disk."""

    memory: int
    output: int

    def __add__(self, other):
        return Estimate(self.memory + other.memory, self.output + other.output)

    def times(self, n: int, keep: bool = True) -> Estimate:
        """``n`` such jobs: their outputs add up; their memory too if ``keep``, else one."""
        return Estimate(self.memory * (n if keep else 1), self.output * n)


def run_estimate(scenario, runs: int = 1) -> Estimate:
    """Memory and disk of ``run`` on ``scenario`` (``runs`` initial states)."""
    method = scenario.method
    steps = step_count(scenario.duration, method.dt)  # the control period, the output grid
    every = getattr(method, "record_every", 1) or 1
    arrays = trajectory_bytes(runs, steps, every)
    rows = runs * (steps // every + 1)
    quaternion = scenario.plant.model is PlantModel.QUATERNION
    columns = (
        len(TRAJECTORY_COLUMNS)
        + (len(ROTOR_COLUMNS) if scenario.actuator.has_rotors else 0)
        + (len(QUATERNION_COLUMNS) if quaternion else 0)
        + (runs > 1)
    )
    csv = rows * columns * CSV_NUMBER_BYTES
    chunk = min(rows, CSV_CHUNK_ROWS) * columns * (8 + 2 * CSV_NUMBER_BYTES)
    metrics = runs * len(METRIC_NAMES) * 8 * 4
    return Estimate(memory=arrays + chunk + metrics, output=csv + arrays + metrics)


def flight_estimate(scenario) -> Estimate:
    """Memory and disk of ``run`` on a flight scenario: its record (one row of
    ``len(COLUMNS) + n`` numbers per recorded instant) as arrays, CSV and ``result.npz``."""
    from ..sim.flight import COLUMNS, METRICS

    rows = round(scenario.duration / scenario.period) // scenario.record_every + 1
    numbers = rows * (len(COLUMNS) + scenario.vehicle.rotors)
    metrics = len(METRICS) * 8 * 4
    return Estimate(
        memory=2 * numbers * 8 + metrics, output=numbers * (CSV_NUMBER_BYTES + 8) + metrics
    )


def sweep_estimate(sweep) -> Estimate:
    """A sweep: one chunk of runs in flight per worker, the kept trajectories, the tables.

    The kept trajectories are those of the first ``sweep.trajectories`` runs, each at
    its own scenario: the duration, control period, recording and actuator of the grid
    cell (and the draws) it belongs to, so that a grid over ``duration`` or
    ``simulation.dt`` is costed at the cells the kept runs fall in, not at run 0's.
    They are re-run one after the other, so their outputs add up and the largest of
    them is in memory at once. A run whose scenario is invalid keeps nothing.
    """
    from ..errors import ScenarioError

    kept = Estimate(0, 0)
    for index in range(min(sweep.trajectories, sweep.total)):
        try:
            scenario = sweep.scenario(sweep.values(index))
            one = flight_estimate(scenario) if sweep.flight else run_estimate(scenario)
        except (ScenarioError, ValueError):
            continue
        kept = Estimate(max(kept.memory, one.memory), kept.output + one.output)
    rows = sweep.total * SWEEP_ROW_BYTES
    per_chunk = sweep.chunk * (SWEEP_ROW_BYTES + RECORD_WIDTH * 8 * 4)
    return Estimate(memory=kept.memory + 2 * rows + per_chunk, output=kept.output + 2 * rows)


RUN_ADVICE = "shorten the run or raise simulation.record_every"


def check(
    estimate: Estimate,
    max_memory_gb: float,
    max_output_gb: float,
    what: str,
    advice: str = RUN_ADVICE,
) -> None:
    """Raise :class:`BudgetError` if ``estimate`` exceeds either budget (GB)."""
    if estimate.memory > max_memory_gb * 1e9:
        raise BudgetError(
            f"{what} would need about {estimate.memory / 1e9:.2f} GB of memory "
            f"(> --max-memory {max_memory_gb:g} GB); raise --max-memory, or "
            f"{advice}"
        )
    if estimate.output > max_output_gb * 1e9:
        raise BudgetError(
            f"{what} would write about {estimate.output / 1e9:.2f} GB "
            f"(> --max-output {max_output_gb:g} GB); raise --max-output, or "
            f"{advice}"
        )


def budget_value(text_or_number, option: str) -> float:
    """A budget in GB from the command line: a finite number > 0, else BudgetError."""
    value = float(text_or_number)
    if not (math.isfinite(value) and value > 0):
        raise BudgetError(f"{option}: must be a positive number of GB, got {text_or_number}")
    return value


def human(n: int) -> str:
    """``n`` bytes as MB or GB, for messages."""
    return f"{n / 1e9:.2f} GB" if n >= 1e9 else f"{n / 1e6:.1f} MB"


__all__ = [
    "DEFAULT_MAX_MEMORY_GB",
    "DEFAULT_MAX_OUTPUT_GB",
    "BudgetError",
    "Estimate",
    "check",
    "flight_estimate",
    "human",
    "run_estimate",
    "sweep_estimate",
]
