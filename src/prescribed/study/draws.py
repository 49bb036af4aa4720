"""A sweep's ``[vary]`` draws for many samples at once, as columns.

Sample j draws every key of ``[vary]``, in sorted key order, from
``default_rng(SeedSequence(seed, spawn_key=(j,)))`` (:meth:`Distribution.draw
<prescribed.study.sweep.Distribution.draw>`, one key after the other).
:func:`draw_columns` gives the same numbers for a column of samples: one generator set
to each sample's state in turn (:func:`prescribed.model.seeds.generators`), the keys
drawn in that order, where consecutive ``uniform`` (or ``normal``) keys are one
``random`` (``standard_normal``) call of their widths together — both consume one
64-bit word per variate, so one call of n + m values gives the n and then the m that two
calls give — written straight into the column's row. The offset and scale are applied to
the whole column afterwards, element by element as the draw of one sample does
(offset + scale · variate). A ``choice`` key keeps the index drawn for each sample; a
``uniform_rotation`` key draws its quaternion sample by sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.quaternion import uniform_quaternions
from ..model.seeds import generators


@dataclass(frozen=True)
class DrawnColumns:
    """The draws of S samples.

    ``numbers`` hold, for each continuous key (``uniform``, ``normal``,
    ``uniform_rotation``), shape (S, *shape) of float; ``chosen`` hold, for each
    ``choice`` key, the index drawn, shape (S,) of int64; ``items`` the key's choices.
    """

    numbers: dict
    chosen: dict
    items: dict

    def value(self, key: str, sample: int):
        """Key ``key``'s draw of sample position ``sample`` as :meth:`Distribution.draw`
        gives it (a float, a list, or the chosen item)."""
        if key in self.numbers:
            return self.numbers[key][sample].tolist()
        return self.items[key][int(self.chosen[key][sample])]

    def __contains__(self, key) -> bool:
        return key in self.numbers or key in self.chosen


def draw_columns(vary: dict, seed: int, samples) -> DrawnColumns:
    """Every key of ``vary`` (name → Distribution) drawn for each sample index in ``samples``.

    Parameters
    ----------
    vary : dict
        The sweep's ``[vary]`` table.
    seed : int
        The sweep's seed.
    samples : array_like of int, shape (S,)
        Sample indices j (0 ≤ j < 2³²).

    Returns
    -------
    DrawnColumns
        The same numbers as ``vary[key].draw(rng)`` for each key in sorted order with
        ``rng = default_rng(SeedSequence(seed, spawn_key=(j,)))`` (see the module docstring).
    """
    samples = np.asarray(samples, dtype=np.int64).reshape(-1)
    count = len(samples)
    steps: list[tuple] = []  # (kind, target): what each sample draws, in order
    blocks: list[tuple] = []  # (kind, array (S, width), [(key, offset, scale, start, stop)])
    numbers: dict = {}
    chosen: dict = {}
    items: dict = {}
    for key in sorted(vary):
        distribution = vary[key]
        if distribution.choice is not None:
            chosen[key] = np.zeros(count, dtype=np.int64)
            items[key] = distribution.choice
            steps.append(("choice", (chosen[key], len(distribution.choice))))
            continue
        if distribution.uniform_rotation:
            numbers[key] = np.zeros((count, 4))
            steps.append(("rotation", numbers[key]))
            continue
        kind = "uniform" if distribution.uniform is not None else "normal"
        pair = distribution.uniform or distribution.normal
        offset, high = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in pair))
        scale = high - offset if kind == "uniform" else high
        if not (steps and steps[-1][0] == kind):
            blocks.append((kind, [], []))
            steps.append((kind, len(blocks) - 1))
        width = sum(stop - start for *_, start, stop in blocks[-1][2])
        blocks[-1][2].append((key, offset, scale, width, width + offset.size))
    raws = [
        np.zeros((count, sum(stop - start for *_, start, stop in parts))) for _, _, parts in blocks
    ]
    if steps:
        _fill(steps, raws, seed, samples)
    for raw, (_, _, parts) in zip(raws, blocks, strict=True):
        for key, offset, scale, start, stop in parts:
            variate = raw[:, start:stop].reshape(count, *offset.shape)
            numbers[key] = offset + scale * variate
    return DrawnColumns(numbers, chosen, items)


def _fill(steps, raws, seed: int, samples) -> None:
    """Draw each sample's steps in order, into row k of their columns."""
    for k, rng in enumerate(generators(seed, samples)):
        for kind, target in steps:
            if kind == "uniform":
                rng.random(out=raws[target][k])
            elif kind == "normal":
                rng.standard_normal(out=raws[target][k])
            elif kind == "choice":
                target[0][k] = int(rng.integers(target[1]))
            else:
                target[k] = uniform_quaternions(rng, 1)[0]
