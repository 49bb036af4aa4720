"""A user's own reference Θd(t), written on the public reference protocol."""

from dataclasses import dataclass

import numpy as np

import prescribed as ps


@ps.reference
@dataclass(frozen=True)
class FigureEight:
    """Roll and pitch trace a figure eight: φd = a sin(ωt), θd = (a/2) sin(2ωt), ψd = 0 (rad)."""

    amplitude: float = 0.3
    frequency: float = 0.8  # rad/s

    @staticmethod
    def evaluate(t, p, out):  # value, rate and acceleration, compiled by the package
        a, w = p.amplitude, p.frequency
        out[0] = a * np.sin(w * t)
        out[3] = a * w * np.cos(w * t)
        out[6] = -a * w * w * np.sin(w * t)
        out[1] = 0.5 * a * np.sin(2.0 * w * t)
        out[4] = a * w * np.cos(2.0 * w * t)
        out[7] = -2.0 * a * w * w * np.sin(2.0 * w * t)
        out[2] = 0.0
        out[5] = 0.0
        out[8] = 0.0
