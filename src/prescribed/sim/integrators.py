"""Explicit Runge-Kutta methods as Butcher tableaus (data only).

The stepper that uses them lives with the loop (:func:`prescribed.sim.kernel._rk_step`,
and the lanes' C loop); it integrates with any tableau here; tests check each method's observed
order on a problem with a known solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import ArrayField


@dataclass(frozen=True, eq=False)
class Tableau:
    """Explicit Butcher tableau.

    Parameters
    ----------
    name : str
    order : int
        Classical order of accuracy.
    a : ndarray, shape (s, s)
        Strictly lower-triangular stage coefficients.
    b : ndarray, shape (s,)
        Weights; they sum to one.
    c : ndarray, shape (s,)
        Nodes; ``c[i] == a[i].sum()``.
    """

    name: str
    order: int
    a: ArrayField
    b: ArrayField
    c: ArrayField

    def __post_init__(self) -> None:
        a, b, c = (np.asarray(v, dtype=float) for v in (self.a, self.b, self.c))
        s = b.size
        if a.shape != (s, s) or c.shape != (s,):
            raise ValueError(f"tableau {self.name}: inconsistent shapes {a.shape}, {b.shape}")
        if np.any(np.triu(a) != 0.0):
            raise ValueError(f"tableau {self.name}: a must be strictly lower triangular")
        if not np.isclose(b.sum(), 1.0) or not np.allclose(a.sum(axis=1), c):
            raise ValueError(f"tableau {self.name}: b must sum to 1 and c equal the row sums of a")
        for name, v in (("a", a), ("b", b), ("c", c)):
            v.setflags(write=False)
            object.__setattr__(self, name, v)

    @property
    def stages(self) -> int:
        """Number of stages s."""
        return int(np.size(self.b))


EULER = Tableau("euler", 1, [[0.0]], [1.0], [0.0])
MIDPOINT = Tableau("midpoint", 2, [[0.0, 0.0], [0.5, 0.0]], [0.0, 1.0], [0.0, 0.5])
RK3 = Tableau(
    "rk3",
    3,
    [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [-1.0, 2.0, 0.0]],
    [1 / 6, 2 / 3, 1 / 6],
    [0.0, 0.5, 1.0],
)
RK4 = Tableau(
    "rk4",
    4,
    [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
    [1 / 6, 1 / 3, 1 / 3, 1 / 6],
    [0.0, 0.5, 0.5, 1.0],
)
"""The classical fourth-order Runge-Kutta tableau, the default method."""

TABLEAUS = {t.name: t for t in (EULER, MIDPOINT, RK3, RK4)}
"""The built-in tableaux by name: ``"euler"``, ``"midpoint"``, ``"rk3"``, ``"rk4"``, the values
``[simulation] method`` accepts besides the adaptive SciPy methods."""
