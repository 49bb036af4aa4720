"""A chunk of a sweep as columns: one value column per key, one parse per distinct scenario.

Every ``[vary]`` or ``[grid]`` key of a chunk is a column of values, one per run: the
draws of every sample at once (:func:`prescribed.model.seeds.generators`), the grid
cell's values by cell. The keys that set the ``[initial]`` table become the initial
states of the runs, an array; every other key selects the run's *variant*, the
scenario the run flies apart from its initial state. A variant is parsed once, through
the public parser on its document, with the initial table of its first run, which
checks that table's form for all its runs (the sampled values are finite numbers of a
fixed shape; a sampled quaternion too near zero, which the parser refuses, is parsed
run by run). Its runs go into one :func:`~prescribed.sim.simulate.pack` call, wherever
they lie in the chunk, and variants whose law, reference, disturbance, step and
duration compile to the same blocks are stacked into one batch.

A run whose variant or initial table is refused is ``invalid``, with the message the
parser gives its own document (the parse of its variant and table, which is the same
for every run that shares them).

The rows are columns too: ``run``, ``cell``, ``sample``, the values (a vector ``key``
as ``key[0]``, ``key[1]``, …; a table ``key`` as ``key.field``), ``status``,
``message``, ``initial_error_norm`` and the metrics, in the order and with the types a
table of one dict per run would have.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ScenarioError
from ..scenario.schema import initial_errors
from ..sim.metrics import METRIC_NAMES, MetricSpec
from ..sim.result import Status
from ..sim.simulate import Adaptive, FixedStep, PackedBatch, pack, run_packed, stack
from .draws import draw_columns

#: Attitude forms of the ``[initial]`` table, and how many numbers each holds.
_FORMS = {"attitude": 3, "quaternion": 4}
#: A sampled quaternion below this norm is checked by parsing its run's document.
_NEAR_ZERO = 1e-9
_LABELS = {int(s): s.label for s in Status}
_VALID = ("message", "initial_error_norm", "status", *METRIC_NAMES)
_INVALID = ("status", "message")


def initial_key(key: str) -> bool:
    """Whether sweep key ``key`` sets the ``[initial]`` table or one of its fields."""
    return key == "initial" or (key.startswith("initial.") and key.count(".") == 1)


def flat_columns(values: dict) -> dict:
    """Sampled values as table columns: vectors become key[0], key[1], …; tables key.field."""
    out = {}
    for key, value in values.items():
        if isinstance(value, dict):  # a whole table, e.g. a controller of the grid
            out.update(flat_columns({f"{key}.{k}": v for k, v in value.items()}))
        elif isinstance(value, list):
            flat = np.asarray(value, dtype=float).ravel()
            for i, v in enumerate(flat):
                out[f"{key}[{i}]"] = float(v)
        else:
            out[key] = value
    return out


@dataclass(frozen=True, eq=False)
class Group:
    """Runs that share one compiled law, reference, disturbance, step and duration.

    ``runs`` are the chunk positions of the batch's rows, in order.
    """

    batch: PackedBatch
    runs: np.ndarray
    duration: float
    method: FixedStep


@dataclass(frozen=True, eq=False)
class PreparedChunk:
    """Runs [start, stop) of a sweep, drawn, validated and packed; nothing simulated.

    ``columns`` are the table's columns so far (arrays or lists of N values), ``order``
    the order of all the table's columns; ``gaps`` give, for a column that some runs do
    not have, which runs have it (their table shows NaN in the others). ``valid`` marks
    the runs that simulate; ``groups`` hold their batches.
    """

    start: int
    stop: int
    columns: dict
    valid: np.ndarray
    groups: tuple[Group, ...]
    backend: str = "auto"
    order: tuple[str, ...] = ()
    gaps: dict = field(default_factory=dict)

    def rows(self) -> dict[int, dict]:
        """Run index → the run's row so far, as a dict (for reading one run's values)."""
        out = {}
        for k, index in enumerate(range(self.start, self.stop)):
            row = {}
            for name in self.order:
                if name not in self.columns or not self.gaps.get(name, _ALL)[k]:
                    continue
                value = self.columns[name][k]
                row[name] = value.item() if isinstance(value, np.generic) else value
            out[index] = row
        return out


class _All:
    """Every run has the column."""

    def __getitem__(self, k) -> bool:
        return True


_ALL = _All()


def prepare(sweep, start: int, stop: int) -> PreparedChunk:
    """Draw, validate and pack runs [start, stop) of ``sweep`` (see the module docstring)."""
    n = stop - start
    index = np.arange(start, stop, dtype=np.int64)
    cell, sample = np.divmod(index, sweep.runs)
    samples, by_sample = np.unique(sample, return_inverse=True)
    cells, by_cell = np.unique(cell, return_inverse=True)
    vary = sorted(sweep.vary)
    drawn = draw_columns(sweep.vary, sweep.seed, samples)
    cell_values = [sweep.cell(int(c)) for c in cells]

    # how each key reaches a run: a drawn value (by sample) or a grid value (by cell)
    def value_of(key, k):
        return drawn.value(key, by_sample[k]) if key in drawn else cell_values[by_cell[k]][key]

    # initial fields drawn run by run (a grid over the whole [initial] table replaces them)
    sampled = set() if "initial" in sweep.grid else {k for k in drawn.numbers if initial_key(k)}
    # a run's variant: its choices, its other drawn numbers (by their bits) and its cell
    labels = [(by_sample, drawn.chosen[k]) for k in drawn.chosen]
    labels += [
        (by_sample, _bit_codes(drawn.numbers[k])) for k in drawn.numbers if not initial_key(k)
    ]
    labels.append((by_cell, _codes([repr(v) for v in cell_values])))
    structure = _ids(n, labels)
    odd = _near_zero(drawn, sampled, len(samples))[by_sample]
    message = np.full(n, "", dtype=object)
    valid = np.ones(n, dtype=bool)
    errors = np.full(n, np.nan)
    members: dict[tuple, list] = {}
    by_structure = np.argsort(structure, kind="stable")
    bounds = np.flatnonzero(np.diff(structure[by_structure])) + 1
    variants = np.split(by_structure, bounds)
    for positions in [p for v in variants for p in _with_representative(v, odd)]:
        usual = positions[~odd[positions]]
        first = int(usual[0] if len(usual) else positions[0])  # the run parsed for all
        values = {key: value_of(key, first) for key in (*vary, *sorted(sweep.grid))}
        for k in positions[odd[positions]]:  # a sampled quaternion near zero: as its own
            if k == first:  # document says
                continue
            try:
                sweep.parse(sweep.document(start + int(k))[0])
            except ScenarioError as exc:
                valid[k], message[k] = False, str(exc)
        try:
            sc = sweep.parse(sweep.document_of(values))
            if isinstance(sc.method, Adaptive):
                raise ScenarioError("simulation.method", "sweeps need a fixed-step method")
        except ScenarioError as exc:
            message[positions[valid[positions]]] = str(exc)
            valid[positions] = False
            continue
        states = _initial_states(sc, positions, sampled, drawn, by_sample)
        keep = valid[positions]
        positions, states = positions[keep], states[keep]
        if not len(positions):
            continue
        error = initial_errors(sc, states)  # |e| by the dot product numpy.linalg.norm takes
        errors[positions] = np.sqrt(np.matmul(error[:, None, :], error[:, :, None])[:, 0, 0])
        deadline = sc.deadline if sc.deadline is not None else sweep.base_deadline()
        batch = pack(
            sc.plant,
            sc.controller,
            sc.reference,
            sc.disturbance,
            states,
            MetricSpec(tol=sc.tol, deadline=deadline),
            sc.actuator,
            sc.sensors,
            run_index=index[positions],
        )
        method = sc.method
        key = (
            *batch.blocks,
            method.dt,
            method.substeps,
            method.tableau.name,
            sc.duration,
            sc.plant.model,
        )
        members.setdefault(key, []).append((batch, positions, sc))
    groups = []
    for parts in members.values():
        sc = parts[0][2]
        method = FixedStep(
            dt=sc.method.dt,
            tableau=sc.method.tableau,
            substeps=sc.method.substeps,
            record_every=0,
            backend=sweep.backend,
        )
        groups.append(
            Group(
                stack([b for b, _, _ in parts]),
                np.concatenate([p for _, p, _ in parts]),
                sc.duration,
                method,
            )
        )
    columns, order, gaps = _value_columns(
        sweep, n, index, cell, sample, vary, drawn, by_sample, cell_values, by_cell, valid
    )
    columns["status"] = np.where(valid, "", Status.INVALID.label).astype(object)
    columns["message"] = message
    columns["initial_error_norm"] = errors
    gaps.update(status=~valid, initial_error_norm=valid)
    return PreparedChunk(start, stop, columns, valid, tuple(groups), sweep.backend, order, gaps)


def _ids(n: int, parts) -> np.ndarray:
    """One integer per run, equal where every (positions, codes) part gives equal codes
    (``codes[positions]`` is the run's code), numbered in order of first appearance."""
    ids = np.zeros(n, dtype=np.int64)
    for positions, codes in parts:
        per_run = np.asarray(codes, dtype=np.int64)[positions]
        # the pair (ids so far, code) as one number, renumbered densely
        _, ids = np.unique(ids * (per_run.max(initial=0) + 1) + per_run, return_inverse=True)
        ids = ids.reshape(-1)
    _, first, ids = np.unique(ids, return_index=True, return_inverse=True)
    return np.argsort(np.argsort(first))[ids.reshape(-1)]


def _codes(labels) -> np.ndarray:
    """An integer per label, equal for equal labels."""
    codes = {label: i for i, label in enumerate(dict.fromkeys(labels))}
    return np.array([codes[label] for label in labels], dtype=np.int64)


def _bit_codes(numbers: np.ndarray) -> np.ndarray:
    """An integer per row of ``numbers`` (S, …), equal where the rows hold the same bits."""
    bits = np.ascontiguousarray(numbers).view(np.uint64).reshape(len(numbers), -1)
    if not bits.shape[1]:
        return np.zeros(len(numbers), dtype=np.int64)
    _, codes = np.unique(bits, axis=0, return_inverse=True)
    return codes.reshape(-1)


def _near_zero(drawn, sampled, count: int) -> np.ndarray:
    """Per sample, whether its sampled ``initial.quaternion`` is too near zero to take
    without the parser, shape (count,) of bool."""
    if "initial.quaternion" not in sampled:
        return np.zeros(count, dtype=bool)
    numbers = drawn.numbers["initial.quaternion"]
    q = numbers.reshape(len(numbers), -1)
    return np.sqrt(np.einsum("ij,ij->i", q, q)) < _NEAR_ZERO


def _with_representative(positions, odd):
    """A variant's runs as one part, or, when every run's sampled quaternion is near zero
    (no run stands for the others), one part per run."""
    if odd[positions].all():
        return [positions[i : i + 1] for i in range(len(positions))]
    return [positions]


def _initial_states(sc, positions, sampled, drawn, by_sample):
    """The initial states of the runs at ``positions`` of one variant, shape (n, 6|7)."""
    quaternion = sc.initial.shape[0] == 7
    form = "quaternion" if quaternion else "attitude"
    parts = []
    for name, width, offset in ((form, _FORMS[form], 0), ("rate", 3, _FORMS[form])):
        key = f"initial.{name}"
        if key in sampled:
            column = drawn.numbers[key]
            part = column.reshape(len(column), -1)[by_sample[positions]]
        else:
            part = np.broadcast_to(sc.initial[offset : offset + width], (len(positions), width))
        parts.append(part)
    return np.ascontiguousarray(np.concatenate(parts, axis=1))


def _value_columns(
    sweep, n, index, cell, sample, vary, drawn, by_sample, cell_values, by_cell, valid
):
    """The table's first columns (run, cell, sample, the values) and the order of all of
    them, as a table of one dict per run would order them (first appearance)."""
    columns: dict = {"run": index.copy(), "cell": cell, "sample": sample}
    gaps: dict = {}
    templates = []  # per key: a column-name tuple per run, as an id into a list of tuples
    for key in (*vary, *sorted(sweep.grid)):
        if key in drawn.numbers:  # one shape for every draw
            numbers = drawn.numbers[key]
            names = tuple(flat_columns({key: numbers[0].tolist()}))
            if len(names) == 1 and names[0] == key:
                columns[key] = numbers[by_sample]
            else:
                array = numbers.reshape(len(numbers), -1)[by_sample]
                for i, name in enumerate(names):
                    columns[name] = np.ascontiguousarray(array[:, i])
            templates.append(([names], np.zeros(n, dtype=np.int64)))
            continue
        if key in drawn.chosen:  # by the index each sample drew
            items, by = drawn.items[key], drawn.chosen[key][by_sample]
        else:
            items, by = [v[key] for v in cell_values], by_cell
        flats = [flat_columns({key: item}) for item in items]
        shapes = list(dict.fromkeys(tuple(f) for f in flats))
        shape_of = np.array([shapes.index(tuple(f)) for f in flats], dtype=np.int64)
        for name in dict.fromkeys(name for names in shapes for name in names):
            per_item = [f.get(name, np.nan) for f in flats]
            columns[name] = [per_item[i] for i in by]
            if any(name not in f for f in flats):
                gaps[name] = np.array([name in flats[i] for i in by], dtype=bool)
        templates.append((shapes, shape_of[by]))
    suffix = np.where(valid, 1, 0)
    label = np.zeros(n, dtype=np.int64)
    for shapes, ids in templates:
        label = label * (len(shapes) + 1) + ids
    label = label * 2 + suffix
    _, first = np.unique(label, return_index=True)
    order: dict = dict.fromkeys(("run", "cell", "sample"))
    for k in sorted(first):
        for shapes, ids in templates:
            order.update(dict.fromkeys(shapes[ids[k]]))
        order.update(dict.fromkeys(_VALID if valid[k] else _INVALID))
    return columns, tuple(order), gaps


def simulate(prepared: PreparedChunk):
    """Run the prepared groups; return the chunk's rows as a pandas DataFrame."""
    outcomes = [
        (group, run_packed(group.batch, group.duration, group.method)) for group in prepared.groups
    ]
    return table(prepared, outcomes)


def table(prepared: PreparedChunk, outcomes):
    """The chunk's rows as a pandas DataFrame, given what its groups gave.

    Parameters
    ----------
    prepared : PreparedChunk
        The chunk.
    outcomes : iterable of (Group, SimResult)
        Each group of ``prepared`` with the result of its batch (row k of the result is
        run ``group.runs[k]``); a group left out keeps its runs ``invalid``.
    """
    import pandas as pd

    n = prepared.stop - prepared.start
    columns = dict(prepared.columns)
    status = np.full(n, Status.INVALID.label, dtype=object)
    metrics = np.full((n, len(METRIC_NAMES)), np.nan)
    message = np.array(columns["message"], dtype=object)
    for group, res in outcomes:
        status[group.runs] = [_LABELS[int(s)] for s in res.status]
        finite = np.isfinite(res.metrics)  # as JSON: a non-finite metric is null
        metrics[group.runs] = np.where(finite, res.metrics, np.nan)
        for row, text in res.messages.items():
            message[group.runs[row]] = text
    columns["status"], columns["message"] = status, message
    for i, name in enumerate(METRIC_NAMES):
        columns[name] = metrics[:, i]
    order = list(prepared.order)
    order += [name for name in METRIC_NAMES if name not in order]
    frame = pd.DataFrame({name: _listed(columns[name]) for name in order})
    for name in METRIC_NAMES:
        frame[name] = frame[name].astype(float)
    return frame


def _listed(column):
    """A column as pandas is given it: numbers as arrays, anything else as a list of objects
    (so that it infers the type a table of one dict per run would have)."""
    if isinstance(column, np.ndarray) and column.dtype != object:
        return column
    return list(column)
