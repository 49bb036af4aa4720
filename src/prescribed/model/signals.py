"""Per-axis signals with exact first and second time derivatives.

Both references Θd(t) and disturbances d(t) use the per-axis sinusoid
``offset + amplitude·sin(frequency·t + phase)``; a constant is the sinusoid with
zero amplitude. On the compiled path a signal is a packed flat array of 12:
offset, amplitude, frequency and phase, three entries each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_vector
from .._jit import jit
from .reference_protocol import reference

OFFSET, AMPLITUDE, FREQUENCY, PHASE = 0, 1, 2, 3


@reference
@dataclass(frozen=True, eq=False)
class Sinusoid:
    """Per-axis sinusoid ``offset + amplitude·sin(frequency·t + phase)``.

    Parameters
    ----------
    offset, amplitude : array_like, shape (3,)
        In the signal's unit (rad for a reference, N·m or rad/s² for a disturbance).
    frequency : array_like, shape (3,)
        Angular frequency in rad/s.
    phase : array_like, shape (3,)
        Phase in rad.
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray = (0.0, 0.0, 0.0)
    offset: np.ndarray = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for name in ("amplitude", "frequency", "phase", "offset"):
            object.__setattr__(self, name, finite_vector(getattr(self, name), name))

    def packed(self) -> np.ndarray:
        """Offset, amplitude, frequency, phase concatenated, shape (12,)."""
        return np.concatenate([self.offset, self.amplitude, self.frequency, self.phase])

    @staticmethod
    def evaluate(t, p, out):
        """Value, rate and acceleration at ``t`` into ``out`` (9,), the reference protocol."""
        for i in range(3):
            a = p.amplitude[i]
            if a == 0.0:  # constants and idle axes cost no sine
                out[i] = p.offset[i]
                out[3 + i] = 0.0
                out[6 + i] = 0.0
                continue
            w = p.frequency[i]
            arg = w * t + p.phase[i]
            s = np.sin(arg)
            out[i] = p.offset[i] + a * s
            out[3 + i] = a * w * np.cos(arg)
            out[6 + i] = -a * w * w * s

    def __call__(self, t):
        """Value, first and second derivative at times ``t``; each shape ``t.shape + (3,)``."""
        t = np.asarray(t, dtype=float)[..., None]
        arg = self.frequency * t + self.phase
        value = self.offset + self.amplitude * np.sin(arg)
        rate = self.amplitude * self.frequency * np.cos(arg)
        accel = -self.amplitude * self.frequency**2 * np.sin(arg)
        return value, rate, accel


@reference
@dataclass(frozen=True, eq=False)
class Constant:
    """A constant per-axis signal ``value`` (shape (3,)); its derivatives are zero."""

    value: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "value", finite_vector(self.value, "value"))

    def as_sinusoid(self) -> Sinusoid:
        """The same signal as a zero-amplitude :class:`Sinusoid`."""
        return Sinusoid(amplitude=np.zeros(3), frequency=np.zeros(3), offset=self.value)

    def packed(self) -> np.ndarray:
        """See :meth:`Sinusoid.packed`."""
        return self.as_sinusoid().packed()

    @staticmethod
    def evaluate(t, p, out):
        """Θd = value, Θ̇d = Θ̈d = 0 into ``out`` (9,), the reference protocol."""
        for i in range(3):
            out[i] = p.value[i]
            out[3 + i] = 0.0
            out[6 + i] = 0.0

    def __call__(self, t):
        """See :meth:`Sinusoid.__call__`."""
        return self.as_sinusoid()(t)


ZERO_SIGNAL = Constant(np.zeros(3))


@jit(inline="always")
def _axis_value(t, packed, i):
    amplitude = packed[3 * AMPLITUDE + i]
    if amplitude == 0.0:  # constants and idle axes cost no sine
        return packed[3 * OFFSET + i]
    arg = packed[3 * FREQUENCY + i] * t + packed[3 * PHASE + i]
    return packed[3 * OFFSET + i] + amplitude * np.sin(arg)


@jit(inline="always")
def signal_value(t, packed):
    """Value of a packed signal at time ``t`` as a 3-tuple."""
    return _axis_value(t, packed, 0), _axis_value(t, packed, 1), _axis_value(t, packed, 2)
