"""Figures. Each function draws one run of a :class:`~prescribed.sim.result.SimResult`.

Functions take optional ``axes`` (three stacked axes, one per channel) or
``ax`` and return the figure. ts is marked with a dashed vertical line, and a
run that stopped early is marked where it stopped.
"""

from __future__ import annotations

import numpy as np

_ANGLES = ("φ", "θ", "ψ")
_COLORS = ("C0", "C1", "C2")


def _three_axes(axes, title):
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.0, 6.0), constrained_layout=True)
    else:
        fig = axes[0].figure
    if title:
        axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    return fig, axes


def _decorate(ax, result, run, deadline):
    if deadline is not None:
        ax.axvline(deadline, color="0.4", ls="--", lw=0.9)
    if result.statuses()[run].label != "ok":
        t_stop = result.metrics_of(run)["end_time"]
        if t_stop is not None:
            ax.axvline(t_stop, color="red", ls=":", lw=1.0)
    ax.grid(True, alpha=0.3)


def _valid(result, run):
    n = int(result.rows[run])
    return result.time[:n], n


def plot_attitude(result, run=0, deadline=None, axes=None, title=None):
    """Θ against Θd per axis (the paper's Figs. 2 and 5)."""
    fig, axes = _three_axes(axes, title)
    t, n = _valid(result, run)
    for i, ax in enumerate(axes):
        ax.plot(t, result.state[run, :n, i], color=_COLORS[i], label=f"{_ANGLES[i]}")
        ax.plot(t, result.reference[run, :n, i], "k--", lw=1.0, label=f"{_ANGLES[i]}d")
        ax.set_ylabel(f"{_ANGLES[i]} (rad)")
        ax.legend(loc="upper right", fontsize=8)
        _decorate(ax, result, run, deadline)
    return fig


def plot_errors(result, run=0, deadline=None, axes=None, title=None):
    """Tracking errors z1 = Θ − Θd per axis (the paper's Figs. 3 and 6)."""
    fig, axes = _three_axes(axes, title)
    t, n = _valid(result, run)
    error = result.error[run, :n]
    for i, ax in enumerate(axes):
        ax.plot(t, error[:, i], color=_COLORS[i])
        ax.set_ylabel(f"z1,{_ANGLES[i]} (rad)")
        _decorate(ax, result, run, deadline)
    return fig


def plot_torque(result, run=0, deadline=None, axes=None, title=None):
    """Commanded torques τ1, τ2, τ3 (the paper's Figs. 4 and 7).

    When a few final samples of a failing run dwarf the rest, the axis is
    limited to the bulk of the data and the off-scale peak is written on it.
    """
    fig, axes = _three_axes(axes, title)
    t, n = _valid(result, run)
    for i, ax in enumerate(axes):
        tau = result.torque[run, :n, i]
        ax.plot(t, tau, color=_COLORS[i])
        ax.set_ylabel(f"τ{i + 1} (N·m)")
        if tau.size:
            bulk = np.percentile(np.abs(tau), 99.0)
            peak = np.max(np.abs(tau))
            if bulk > 0 and peak > 20 * bulk:
                ax.set_ylim(-3 * bulk, 3 * bulk)
                k = int(np.argmax(np.abs(tau)))
                ax.text(
                    0.01,
                    0.95,
                    f"off scale: |τ{i + 1}| = {peak:.3g} N·m at t = {t[k]:.3f} s",
                    transform=ax.transAxes,
                    va="top",
                    fontsize=8,
                    color="red",
                )
        _decorate(ax, result, run, deadline)
    return fig


def plot_error_norms(results, deadlines, tol, ax=None, title=None):
    """max_i |z1_i| on a log scale for several labelled runs (first run of each result)."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(7.0, 4.0), constrained_layout=True)
    else:
        fig = ax.figure
    for i, (label, result) in enumerate(results.items()):
        color = f"C{i % 10}"
        t, n = _valid(result, 0)
        e = np.max(np.abs(result.error[0, :n]), axis=1)
        ax.semilogy(t, np.maximum(e, 1e-16), color=color, label=label)
    for ts in sorted(set(deadlines)):
        ax.axvline(ts, color="0.4", ls="--", lw=0.9)
    ax.axhline(tol, color="k", ls=":", lw=0.9, label=f"tol = {tol} rad")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("max |z1| (rad)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return fig
