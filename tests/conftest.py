import numpy as np
import pytest

import prescribed as ps
from prescribed.model.signals import Sinusoid

PAPER_X0 = np.array([0.3, 0.2, -0.4, 0.0, 0.0, 0.0])


def paper_disturbance(enters=ps.DisturbanceInput.TORQUE):
    """d = [-0.5 cos t, 0, -0.5 sin t], Section IV."""
    signal = Sinusoid(amplitude=(-0.5, 0, -0.5), frequency=(1, 0, 1), phase=(np.pi / 2, 0, 0))
    return ps.Disturbance(signal, enters)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
