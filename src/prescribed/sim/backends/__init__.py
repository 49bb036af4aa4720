"""Backends a fixed-step batch may run on besides the Numba kernel (:mod:`..kernel`).

:mod:`.lanes` runs blocks of runs in lock step in vectorised C generated from the
blocks' Python source (:mod:`.lanes_source` writes it around the fixed loop of
:mod:`.lanes_template`); it registers itself with :func:`..simulate.register_backend`
as ``"lanes"`` when the package is imported.
"""
