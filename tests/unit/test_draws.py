"""A sweep's draws as columns are, sample by sample, what Distribution.draw gives in key order."""

import numpy as np
import pytest

from prescribed.study.draws import draw_columns
from prescribed.study.sweep import Distribution

VARY = {
    "a.scalar": Distribution(uniform=(-1.0, 2.0)),
    "b.vector": Distribution(uniform=([-1.0, 0.0, 2.0], [1.0, 0.5, 2.0])),
    "c.broadcast": Distribution(uniform=(0.0, [1.0, 2.0])),
    "d.normal": Distribution(normal=([0.0, 1.0], [1.0, 0.1])),
    "e.normal": Distribution(normal=(3.0, 0.0)),
    "f.choice": Distribution(choice=[1, [2.0, 3.0], {"x": 1.0}]),
    "g.rotation": Distribution(uniform_rotation=True),
    "h.matrix": Distribution(normal=([[1.0, 2.0], [3.0, 4.0]], 0.5)),
    "i.uniform": Distribution(uniform=([0.0], [1.0])),
}


@pytest.mark.parametrize(
    "keys",
    [
        sorted(VARY),
        ["a.scalar", "b.vector", "c.broadcast"],
        ["d.normal", "e.normal", "h.matrix"],
        ["f.choice"],
        ["g.rotation", "i.uniform"],
        [],
    ],
)
def test_each_sample_draws_what_its_own_generator_draws_key_after_key(keys):
    vary = {key: VARY[key] for key in keys}
    samples = [3, 0, 999, 3, 2**32 - 1]
    drawn = draw_columns(vary, 20261213, samples)
    for position, j in enumerate(samples):
        rng = np.random.default_rng(np.random.SeedSequence(20261213, spawn_key=(j,)))
        for key in sorted(vary):
            expected = vary[key].draw(rng)
            mine = drawn.value(key, position)
            assert mine == expected and type(mine) is type(expected), (key, j)


def test_numbers_keep_the_shape_of_the_bounds():
    drawn = draw_columns(VARY, 1, range(4))
    assert drawn.numbers["a.scalar"].shape == (4,)
    assert drawn.numbers["c.broadcast"].shape == (4, 2)
    assert drawn.numbers["h.matrix"].shape == (4, 2, 2)
    assert drawn.numbers["g.rotation"].shape == (4, 4)
    assert np.allclose(np.linalg.norm(drawn.numbers["g.rotation"], axis=1), 1.0)
    assert set(drawn.chosen["f.choice"].tolist()) <= {0, 1, 2}
    assert "f.choice" in drawn and "z" not in drawn
