"""One compiled entry point for every control law.

Numba cannot cache a kernel that receives a law as a function argument, so
the simulator calls :func:`control_torque` with the law's integer id
(``Controller.law_id``). Strings never reach this module: the scenario layer
maps names to controller objects, and objects carry their id.
"""

from __future__ import annotations

from .._jit import jit
from . import open_loop, paper_ppt


@jit
def control_torque(law_id, t, x, ref, p, memory, tau):
    """Evaluate law ``law_id`` at time ``t`` and state ``x``; writes ``tau`` (N·m).

    Parameters
    ----------
    law_id : int
    t : float
        Time in s.
    x : ndarray, shape (6,)
    ref : ndarray, shape (9,)
        Θd, Θ̇d, Θ̈d.
    p : ndarray
        The law's packed parameters.
    memory : ndarray
        The law's internal state, updated in place (empty for static laws).
    tau : ndarray, shape (3,)
        Output torque.
    """
    if law_id == paper_ppt.PAPER_PPT_ID:
        paper_ppt.torque(t, x, ref, p, memory, tau)
    else:
        open_loop.torque(t, x, ref, p, memory, tau)
