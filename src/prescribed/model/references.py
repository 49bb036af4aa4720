"""Reference attitudes Θd(t) with exact first and second derivatives.

A reference is any block of the reference protocol
(:mod:`.reference_protocol`): the built-in :class:`~prescribed.model.signals.Sinusoid`,
:class:`~prescribed.model.signals.Constant`, :class:`~prescribed.model.waypoints.SmoothSteps`
and :class:`~prescribed.model.waypoints.Waypoints`, or a user's, in rad. The seed paper's
Section IV uses Θd = [0.3 sin t, 0.3 cos t, 0]ᵀ, available as :data:`PAPER_REFERENCE`.
"""

from __future__ import annotations

import numpy as np

from .signals import Constant, Sinusoid

PAPER_REFERENCE = Sinusoid(
    amplitude=(0.3, 0.3, 0.0), frequency=(1.0, 1.0, 0.0), phase=(0.0, np.pi / 2, 0.0)
)
"""Θd = [0.3 sin t, 0.3 cos t, 0]ᵀ rad, Section IV of the seed paper."""

__all__ = ["PAPER_REFERENCE", "Constant", "Sinusoid"]
