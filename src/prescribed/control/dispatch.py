"""One compiled entry point for every control law.

Numba cannot cache a kernel that receives a law as a function argument, so
the simulator calls :func:`control_torque` with the law's integer id
(``Controller.law_id``). Strings never reach this module: the scenario layer
maps names to controller objects, and objects carry their id.
"""

from __future__ import annotations

from .._jit import jit
from . import (
    finite_time,
    fixed_time,
    open_loop,
    paper_ppt,
    predefined_time,
    pt_scaling,
    px4_cascade,
    sliding_mode,
)


@jit(inline="always")
def control_torque(law_id, t, x, ref, p, memory, tau):
    """Evaluate law ``law_id`` at time ``t`` and state ``x``; writes ``tau`` (N·m).

    Parameters
    ----------
    law_id : int
    t : float
        Time in s.
    x : ndarray, shape (6,)
        The measured state.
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
    elif law_id == px4_cascade.PX4_CASCADE_ID:
        px4_cascade.torque(t, x, ref, p, memory, tau)
    elif law_id == sliding_mode.SMC_ID:
        sliding_mode.torque(t, x, ref, p, memory, tau)
    elif law_id == finite_time.FINITE_TIME_ID:
        finite_time.torque(t, x, ref, p, memory, tau)
    elif law_id == fixed_time.FIXED_TIME_ID:
        fixed_time.torque(t, x, ref, p, memory, tau)
    elif law_id == pt_scaling.PT_SCALING_ID:
        pt_scaling.torque(t, x, ref, p, memory, tau)
    elif law_id == predefined_time.PREDEFINED_TIME_ID:
        predefined_time.torque(t, x, ref, p, memory, tau)
    else:
        open_loop.torque(t, x, ref, p, memory, tau)
