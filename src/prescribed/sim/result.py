"""Simulation results: a frozen, batch-first :class:`SimResult` and its :class:`Status`."""

from __future__ import annotations

import enum
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from typing import IO

    import pandas as pd
    from matplotlib.figure import Figure

from .metrics import METRIC_NAMES, metrics_dict

TRAJECTORY_COLUMNS = (
    "t",
    "phi",
    "theta",
    "psi",
    "p",
    "q",
    "r",
    "phi_d",
    "theta_d",
    "psi_d",
    "tau_1",
    "tau_2",
    "tau_3",
)
"""The columns of ``trajectory.csv`` (s, rad, rad/s, N·m): time, Θ, ω, Θd and the commanded τ;
the rotors' and the quaternion plant's columns follow them when present."""
#: Columns added after :data:`TRAJECTORY_COLUMNS` when rotors are in the loop.
#: Rows of trajectory.csv formatted at a time by :meth:`SimResult.save`.
CSV_CHUNK_ROWS = 65_536
ROTOR_COLUMNS = ("tau_applied_1", "tau_applied_2", "tau_applied_3", "w_1", "w_2", "w_3", "w_4")
#: Columns added last on the quaternion plant: the attitude quaternion, scalar first.
QUATERNION_COLUMNS = ("q_w", "q_x", "q_y", "q_z")


class Status(enum.IntEnum):
    """How a run ended. Every run ends with one of these."""

    OK = 0  #: reached the end time
    DIVERGED = 1  #: a state or torque became non-finite
    GIMBAL_LOCK = 2  #: |θ| came within the plant's gimbal margin of π/2
    STEP_FAILED = 3  #: the adaptive solver failed to take a step
    INVALID = 4  #: a sweep's sampled scenario was invalid (never simulated)
    LAW_SINGULAR = 5  #: the law is undefined at the measured attitude (|θ| near π/2)
    LAW_ERROR = 6  #: the law raised, or wrote outside ``tau`` or its memory (see ``messages``)
    TIMEOUT = 7  #: the wall-clock limit passed before the run ended
    CRASHED = 8  #: a flight went below its ground plane
    FLYAWAY = 9  #: a flight's position error passed its bound

    @property
    def label(self) -> str:
        """Lower-case name used in files, e.g. ``"gimbal_lock"``."""
        return self.name.lower()


@dataclass(frozen=True, eq=False)
class SimResult:
    """Trajectories and metrics of a batch of N runs on a common time grid.

    Attributes
    ----------
    time : ndarray, shape (R,)
        Recorded control instants t_k = k·dt in s.
    state : ndarray, shape (N, R, 6)
        (φ, θ, ψ, p, q, r) in rad and rad/s; NaN after a run stopped.
    reference : ndarray, shape (N, R, 3)
        Θd in rad.
    torque : ndarray, shape (N, R, 3)
        Commanded torque at t_k in N·m (held until t_{k+1}).
    status : ndarray of Status, shape (N,)
    rows : ndarray of int, shape (N,)
        Number of valid recorded rows of each run.
    metrics : ndarray, shape (N, len(METRIC_NAMES))
        See :mod:`prescribed.sim.metrics`.
    applied_torque : ndarray, shape (N, R, 3)
        Torque the plant received at t_k, N·m (the commanded one for an ideal actuator).
    motor_speed : ndarray, shape (N, R, 4)
        Rotor speeds at t_k in rad/s (NaN without rotors).
    has_rotors : bool
        Whether rotors were in the loop (then files gain :data:`ROTOR_COLUMNS`).
    recorded_quaternion : ndarray, shape (N, R, 4), optional
        The quaternion the plant integrated (the quaternion plant); None on the
        Euler plant, where :attr:`quaternion` derives it from Θ.
    quaternion_plant : bool
        Whether the plant integrated a quaternion (then Θ in ``state`` is
        extracted from it, φ, ψ ∈ (−π, π], ``error`` is wrapped into (−π, π], and
        files gain :data:`QUATERNION_COLUMNS`).
    messages : dict of int to str
        Why run i ended as it did, one line, for the runs that ended ``law_error`` or
        ``timeout`` (the exception a law raised, the index it wrote, the limit).
    """

    time: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    torque: np.ndarray
    status: np.ndarray
    rows: np.ndarray
    metrics: np.ndarray
    applied_torque: np.ndarray
    motor_speed: np.ndarray
    has_rotors: bool = False
    recorded_quaternion: np.ndarray | None = None
    quaternion_plant: bool = False
    messages: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = self.status.shape[0]
        r = self.time.shape[0]
        for name, shape in (
            ("state", (n, r, 6)),
            ("reference", (n, r, 3)),
            ("torque", (n, r, 3)),
            ("rows", (n,)),
            ("metrics", (n, len(METRIC_NAMES))),
            ("applied_torque", (n, r, 3)),
            ("motor_speed", (n, r, 4)),
        ):
            if getattr(self, name).shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {getattr(self, name).shape}")
        q = self.recorded_quaternion
        if q is not None and q.shape != (n, r, 4):
            raise ValueError(f"recorded_quaternion must have shape {(n, r, 4)}, got {q.shape}")
        for name in (*_ARRAYS, "recorded_quaternion"):
            value = getattr(self, name)
            if value is not None:
                value.setflags(write=False)

    @property
    def quaternion(self) -> np.ndarray:
        """The attitude as a unit quaternion (w, x, y, z) at t_k, shape (N, R, 4): the
        plant's own on the quaternion plant, derived from Θ (once) on the Euler plant."""
        if self.recorded_quaternion is not None:
            return self.recorded_quaternion
        cached = self.__dict__.get("_derived_quaternion")
        if cached is None:
            from ..model.quaternion import euler_to_quaternion

            cached = euler_to_quaternion(self.state[..., :3])
            cached.setflags(write=False)
            self.__dict__["_derived_quaternion"] = cached
        return cached

    @property
    def runs(self) -> int:
        """Number of runs N."""
        return self.status.shape[0]

    @property
    def error(self) -> np.ndarray:
        """Tracking error z1 = Θ − Θd (eq. 12), shape (N, R, 3), rad; wrapped into (−π, π]
        on the quaternion plant."""
        error = self.state[..., :3] - self.reference
        if self.quaternion_plant:
            from ..model.quaternion import wrap_angles

            error = wrap_angles(error)
        return error

    def __repr__(self) -> str:
        counts: dict[str, int] = {}
        for status in self.statuses():
            counts[status.label] = counts.get(status.label, 0) + 1
        shown = ", ".join(f"{k} {v}" for k, v in counts.items()) or "none"
        span = f"{self.time[-1]:g} s" if self.time.size else "metrics only"
        return (
            f"SimResult({self.runs} run{'s' if self.runs != 1 else ''}, {self.time.size} "
            f"recorded instants, {span}; status: {shown})"
        )

    def metrics_frame(self) -> pd.DataFrame:
        """Metrics of every run as a pandas DataFrame: ``status``, then :data:`METRIC_NAMES`."""
        import pandas as pd

        frame = pd.DataFrame(self.metrics, columns=list(METRIC_NAMES))
        frame.insert(0, "status", [s.label for s in self.statuses()])
        frame.index.name = "run"
        return frame

    def statuses(self) -> list[Status]:
        """Status of each run."""
        return [Status(int(s)) for s in self.status]

    def __getitem__(self, i: int) -> SimResult:
        """Run ``i`` as a batch of one."""
        sl = slice(i, i + 1) if i >= 0 else slice(i, (i + 1) or None)
        return SimResult(
            self.time,
            self.state[sl],
            self.reference[sl],
            self.torque[sl],
            self.status[sl],
            self.rows[sl],
            self.metrics[sl],
            self.applied_torque[sl],
            self.motor_speed[sl],
            self.has_rotors,
            None if self.recorded_quaternion is None else self.recorded_quaternion[sl],
            self.quaternion_plant,
            _message_of(self.messages, i % self.runs),
        )

    def metrics_of(self, i: int = 0) -> dict[str, Any]:
        """Metrics of run ``i`` as a JSON-ready dict (``status`` included; NaN → None)."""
        out: dict[str, Any] = {"status": Status(int(self.status[i])).label}
        if i % self.runs in self.messages:
            out["message"] = self.messages[i % self.runs]
        out.update(metrics_dict(self.metrics[i]))
        return out

    def plot(self, what: str = "errors", run: int = 0, **kwargs: Any) -> Figure:
        """Draw run ``run`` with :mod:`prescribed.output.plots`; returns the figure.

        ``what`` is ``"attitude"`` (Θ and Θd), ``"errors"`` (z1) or ``"torque"``;
        keyword arguments go to the plotting function (``deadline``, ``axes``, ``title``).
        """
        from ..output import plots

        drawers = {
            "attitude": plots.plot_attitude,
            "errors": plots.plot_errors,
            "torque": plots.plot_torque,
        }
        if what not in drawers:
            raise ValueError(f"what must be one of {sorted(drawers)}, got {what!r}")
        return drawers[what](self, run=run, **kwargs)

    @property
    def columns(self) -> tuple[str, ...]:
        """Trajectory columns: :data:`TRAJECTORY_COLUMNS`, then :data:`ROTOR_COLUMNS` with
        rotors and :data:`QUATERNION_COLUMNS` on the quaternion plant."""
        return (
            TRAJECTORY_COLUMNS
            + (ROTOR_COLUMNS if self.has_rotors else ())
            + (QUATERNION_COLUMNS if self.quaternion_plant else ())
        )

    def _table(self, i: int, start: int, stop: int) -> np.ndarray:
        """Rows start:stop of run ``i`` as one array with :attr:`columns`."""
        parts = [
            self.time[start:stop],
            self.state[i, start:stop],
            self.reference[i, start:stop],
            self.torque[i, start:stop],
        ]
        if self.has_rotors:
            parts += [self.applied_torque[i, start:stop], self.motor_speed[i, start:stop]]
        if self.quaternion_plant:
            parts.append(self.quaternion[i, start:stop])
        return np.column_stack(parts)

    def to_pandas(self) -> pd.DataFrame:
        """Long table: a ``run`` column, then :attr:`columns`; valid rows only."""
        import pandas as pd

        frames = []
        for i in range(self.runs):
            n = int(self.rows[i])
            frame = pd.DataFrame(self._table(i, 0, n), columns=list(self.columns))
            frame.insert(0, "run", i)
            frames.append(frame)
        return pd.concat(frames, ignore_index=True)

    def save(self, directory: str | os.PathLike[str]) -> None:
        """Write ``trajectory.csv``, ``metrics.json`` and ``result.npz`` into ``directory``.

        For a single run the CSV has exactly :data:`TRAJECTORY_COLUMNS` and
        ``metrics.json`` is one object; for a batch the CSV gains a leading
        ``run`` column and ``metrics.json`` holds ``{"runs": [...]}``. The three
        files go to temporaries and are renamed together at the end, so a
        failed or killed save leaves the old ones; they are streamed: the CSV goes out
        :data:`CSV_CHUNK_ROWS` rows at a time and the arrays straight to the
        file, so saving needs little memory beyond the result itself.
        """
        from ..output.files import atomic_files

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        if self.runs == 1:
            metrics = self.metrics_of(0)
        else:
            metrics = {"runs": [self.metrics_of(i) for i in range(self.runs)]}
        names = ("trajectory.csv", "result.npz", "metrics.json")
        with atomic_files(directory, names) as handles:  # the three appear together
            self.write_csv(handles["trajectory.csv"])
            arrays = {name: getattr(self, name) for name in (*_ARRAYS, "quaternion")}
            np.savez(
                handles["result.npz"],
                has_rotors=self.has_rotors,
                quaternion_plant=self.quaternion_plant,
                messages=json.dumps({str(k): v for k, v in self.messages.items()}),
                **arrays,
            )
            handles["metrics.json"].write((json.dumps(metrics, indent=2) + "\n").encode())

    def write_csv(self, handle: IO[bytes]) -> None:
        """The trajectory table of :meth:`save` into a binary file ``handle``, in chunks."""
        import io

        import pandas as pd

        columns = list(self.columns)
        header = True
        for i in range(self.runs):
            n = int(self.rows[i])
            for start in range(0, max(n, 1), CSV_CHUNK_ROWS):
                stop = min(start + CSV_CHUNK_ROWS, n)
                frame = pd.DataFrame(self._table(i, start, stop), columns=columns)
                if self.runs > 1:
                    frame.insert(0, "run", i)
                text = io.StringIO()
                frame.to_csv(text, index=False, header=header)
                handle.write(text.getvalue().encode("utf-8"))
                header = False
        if header:  # no rows at all: the header alone
            names = (["run"] if self.runs > 1 else []) + columns
            handle.write((",".join(names) + "\n").encode("utf-8"))

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> SimResult:
        """Read a result written by :meth:`save`."""
        with np.load(Path(directory) / "result.npz") as data:
            fields = {name: np.array(data[name]) for name in _ARRAYS if name in data}
            quaternion_plant = "quaternion_plant" in data and bool(data["quaternion_plant"])
            recorded = np.array(data["quaternion"]) if quaternion_plant else None
            messages = json.loads(str(data["messages"])) if "messages" in data else {}
            return cls(
                **fields,
                has_rotors=bool(data["has_rotors"]),
                recorded_quaternion=recorded,
                quaternion_plant=quaternion_plant,
                messages={int(k): v for k, v in messages.items()},
            )


def _message_of(messages: dict, i: int) -> dict:
    """Run ``i``'s message as that of run 0 of a batch of one."""
    return {0: messages[i]} if i in messages else {}


_ARRAYS = (
    "time",
    "state",
    "reference",
    "torque",
    "status",
    "rows",
    "metrics",
    "applied_torque",
    "motor_speed",
)
