"""Piecewise-polynomial trajectories: minimum snap through waypoints, and a CSV file's samples.

Minimum snap (Mellinger & Kumar 2011, "Minimum snap trajectory generation and
control for quadrotors", ICRA). Through waypoints P_0 … P_M (m) with
yaws ψ_0 … ψ_M (rad), each flat output σ ∈ {x, y, z, ψ} is, on segment i of
duration T_i, a polynomial of degree 7 in the segment's normalised time
τ = (t − t_i)/T_i ∈ [0, 1]:

    σ_i(τ) = Σ_{n=0}^{7} a_{i,n} τⁿ,        d^kσ/dt^k = T_i^{−k} d^kσ_i/dτ^k.      (1)

The coefficients minimise the integrated squared snap

    J = Σ_i ∫_{t_i}^{t_{i+1}} (d⁴σ/dt⁴)² dt = Σ_i T_i^{−7} ∫_0^1 (σ_i⁽⁴⁾(τ))² dτ = aᵀ Q a,  (2)

    Q_i[n, m] = T_i^{−7} · n!/(n−4)! · m!/(m−4)! / (n + m − 7)   (n, m ≥ 4, else 0),

subject to the linear constraints A a = b:

- σ_i(0) = σ(P_i) and σ_i(1) = σ(P_{i+1}) on every segment (2M rows);
- at every interior waypoint, the 1st to 4th time derivatives of the two
  segments meeting there are equal (4(M − 1) rows);
- rest at both ends: the 1st to 3rd derivatives are zero at t_0 and t_M (6 rows).

The equality-constrained QP is solved once at construction through its KKT
system [2Q Aᵀ; A 0] [a; λ] = [0; b] (sparse LU, SciPy), for the four outputs
at once. Its optimum is in fact C⁶ at the interior waypoints (the
Euler-Lagrange condition of (2)); the snap at the two ends is free, not zero.
The time allocation is T_i = ‖P_{i+1} − P_i‖ / speed (an average speed, m/s);
the optimum in τ does not depend on the time unit, so the system is solved with
the T_i divided by their mean, which keeps it well conditioned. Yaw uses the
same cost as position (Mellinger & Kumar minimise ψ̈² instead); it is not
unwrapped, so give the yaws as the angles to pass through.

:class:`CsvTrajectory` interpolates samples (t_k, x, y, z[, ψ]) with the
natural septic spline: degree 7, C⁶, the 4th to 6th derivatives zero at both
ends. Of all interpolants of the samples with a square-integrable 4th
derivative it has the least ∫ (d⁴σ/dt⁴)² dt (the least-norm property of the
natural splines of degree 2m − 1, here m = 4; Holladay's theorem is m = 2), so
it too is a minimum-snap curve, through given times and with free end
velocities, and it reproduces any cubic exactly.

Both store their breakpoints and local-time coefficients (highest power first,
shape (8, segments, 4)) as fields of the record; :func:`piecewise_polynomial`
evaluates them in compiled code. Outside [t_0, t_M] they hold the end point at
rest (a sampled path that does not start or end at rest steps in velocity there).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from math import factorial

import numpy as np

from .._checks import ArrayField, positive_scalar
from .._jit import jit
from ..output.files import read_capped
from .trajectories import trajectory

#: The largest CSV file a :class:`CsvTrajectory` reads, bytes (16 MiB, about 300,000 rows).
MAX_CSV_BYTES = 16 << 20

#: Degree of every piece, and the number of its coefficients.
DEGREE = 7
COEFFICIENTS = DEGREE + 1


@jit
def piecewise_polynomial(t, knots, coefficients, out):
    """Position to snap and yaw to ψ̈ of a piecewise polynomial at ``t`` into ``out`` (18,).

    Parameters
    ----------
    t : float
        Time, s.
    knots : ndarray, shape (S + 1,)
        Breakpoints, s, increasing.
    coefficients : ndarray, shape (D + 1, S, 4)
        Piece j is Σ_n coefficients[D − n, j, σ]·(t − knots[j])ⁿ for σ = x, y, z, ψ.
    out : ndarray, shape (18,)
        The trajectory protocol's outputs. Outside [knots[0], knots[S]] the end point
        is held with zero derivatives (at the ends themselves, the end piece's).
    """
    last = knots.shape[0] - 1
    degree = coefficients.shape[0] - 1
    for i in range(18):
        out[i] = 0.0
    hold = t < knots[0] or t > knots[last]
    if t <= knots[0]:
        piece, h = 0, 0.0
    elif t >= knots[last]:
        piece, h = last - 1, knots[last] - knots[last - 1]
    else:
        piece, high = 0, last
        while high - piece > 1:  # knots[piece] ≤ t < knots[high]
            middle = (piece + high) // 2
            if knots[middle] <= t:
                piece = middle
            else:
                high = middle
        h = t - knots[piece]
    for axis in range(4):
        orders = 1 if hold else (5 if axis < 3 else 3)
        for k in range(orders):
            value = 0.0
            for j in range(degree - k + 1):  # Horner over the k-th derivative's powers
                n = degree - j
                falling = 1.0
                for m in range(k):
                    falling *= n - m
                value = value * h + falling * coefficients[j, piece, axis]
            out[(3 * k + axis) if axis < 3 else (15 + k)] = value


def snap_cost_matrix(duration: float) -> np.ndarray:
    """Q_i of eq. (2): aᵀ Q_i a = ∫ (d⁴σ/dt⁴)² dt over a segment of ``duration`` (8, 8)."""
    q = np.zeros((COEFFICIENTS, COEFFICIENTS))
    for n in range(4, COEFFICIENTS):
        for m in range(4, COEFFICIENTS):
            q[n, m] = (
                factorial(n) / factorial(n - 4) * factorial(m) / factorial(m - 4) / (n + m - 7)
            )
    return q / duration**7


def _derivative_row(k: int, tau: float) -> np.ndarray:
    """d^k/dτ^k of (1, τ, …, τ⁷) at τ, shape (8,)."""
    row = np.zeros(COEFFICIENTS)
    for n in range(k, COEFFICIENTS):
        row[n] = factorial(n) / factorial(n - k) * tau ** (n - k)
    return row


def minimum_snap_coefficients(values: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """The minimum-snap pieces through ``values`` (M + 1, d) with ``durations`` (M,), s.

    Returns the local-time coefficients, highest power first, shape (8, M, d): piece i
    is Σ_n c[7 − n, i]·(t − t_i)ⁿ. See the module for the QP and its constraints.
    """
    from scipy.sparse import block_diag, bmat, coo_matrix
    from scipy.sparse.linalg import splu

    segments = durations.size
    scaled = durations / durations.mean()  # the optimum in τ is the same in any time unit
    size = COEFFICIENTS * segments
    entries: list = []  # (row, first column, 8 values) of each constraint's nonzero blocks
    b = np.zeros((6 * segments + 2, values.shape[1]))
    row = 0
    for i in range(segments):
        for tau, point in ((0.0, values[i]), (1.0, values[i + 1])):
            entries.append((row, COEFFICIENTS * i, _derivative_row(0, tau)))
            b[row] = point
            row += 1
    for i in range(1, segments):  # derivatives 1 … 4 continuous at interior waypoint i
        before, after = COEFFICIENTS * (i - 1), COEFFICIENTS * i
        for k in range(1, 5):
            entries.append((row, before, _derivative_row(k, 1.0) / scaled[i - 1] ** k))
            entries.append((row, after, -_derivative_row(k, 0.0) / scaled[i] ** k))
            row += 1
    for k in range(1, 4):  # rest at both ends
        entries.append((row, 0, _derivative_row(k, 0.0)))
        entries.append((row + 1, size - COEFFICIENTS, _derivative_row(k, 1.0)))
        row += 2
    rows = np.repeat([r for r, _, _ in entries], COEFFICIENTS)
    columns = np.concatenate([c + np.arange(COEFFICIENTS) for _, c, _ in entries])
    a = coo_matrix(
        (np.concatenate([v for _, _, v in entries]), (rows, columns)), shape=(row, size)
    ).tocsc()
    q = block_diag([2.0 * snap_cost_matrix(s) for s in scaled], format="csc")
    kkt = bmat([[q, a.T], [a, None]], format="csc")
    rhs = np.vstack([np.zeros((size, values.shape[1])), b])
    solution = splu(kkt).solve(rhs)[:size]
    tau_coefficients = solution.reshape(segments, COEFFICIENTS, -1)  # (M, n, d), power n
    powers = np.arange(COEFFICIENTS)
    local = tau_coefficients / durations[:, None, None] ** powers[None, :, None]
    return np.ascontiguousarray(local[:, ::-1].transpose(1, 0, 2))  # (8, M, d), highest first


def _waypoint_rows(value, name: str, columns: int = 3) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be rows of {columns} numbers, got {value!r}") from None
    if arr.ndim != 2 or arr.shape[1] != columns:
        raise ValueError(
            f"{name} must be rows of {columns} numbers (x, y, z in m), got shape {arr.shape}"
        )
    if arr.shape[0] < 2:
        raise ValueError(f"{name} must have at least 2 rows, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    steps = np.linalg.norm(np.diff(arr, axis=0), axis=1)
    if np.any(steps == 0.0):
        k = int(np.argmin(steps))
        raise ValueError(
            f"{name} must not repeat one after another: rows {k} and {k + 1} are "
            f"both {arr[k].tolist()}"
        )
    return arr


def _yaws(value, count: int) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(count, float(arr))
    if arr.shape != (count,):
        raise ValueError(
            f"yaw must be one number or one per waypoint ({count}), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"yaw must be finite, got {arr.tolist()}")
    return arr


def _frozen(obj, **arrays) -> None:
    for name, arr in arrays.items():
        arr = np.ascontiguousarray(arr, dtype=float)
        arr.setflags(write=False)
        object.__setattr__(obj, name, arr)


@trajectory
@dataclass(frozen=True, eq=False)
class MinimumSnap:
    """The minimum-snap trajectory through waypoints, at rest at the first and the last.

    Starts at t = 0 at the first waypoint; segment i lasts ‖P_{i+1} − P_i‖/speed.
    Solved once here (see the module); the record holds the pieces.

    Parameters
    ----------
    waypoints : array_like, shape (K, 3)
        P_0 … P_{K−1}, m, world frame, K ≥ 2, no two consecutive ones equal.
    speed : float
        Average speed of the time allocation, m/s (> 0).
    yaw : float or array_like, shape (K,)
        ψ at each waypoint (one number: the same at every one), rad.

    Attributes
    ----------
    knots : ndarray, shape (K,)
        The waypoints' times t_i, s.
    coefficients : ndarray, shape (8, K − 1, 4)
        Piece i of x, y, z, ψ in powers of (t − t_i), highest first.
    """

    waypoints: np.ndarray
    speed: float = 1.0
    yaw: ArrayField | float = 0.0
    knots: np.ndarray = field(init=False, repr=False)
    coefficients: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        points = _waypoint_rows(self.waypoints, "waypoints")
        speed = positive_scalar(self.speed, "speed")
        yaws = _yaws(self.yaw, points.shape[0])
        durations = np.linalg.norm(np.diff(points, axis=0), axis=1) / speed
        coefficients = minimum_snap_coefficients(np.column_stack([points, yaws]), durations)
        if not np.all(np.isfinite(coefficients)):
            raise ValueError(
                "waypoints must be spaced so that the pieces stay finite, got "
                f"segments of {durations.min():g} to {durations.max():g} s"
            )
        object.__setattr__(self, "speed", speed)
        _frozen(
            self,
            waypoints=points,
            yaw=yaws,
            knots=np.r_[0.0, np.cumsum(durations)],
            coefficients=coefficients,
        )

    @property
    def duration(self) -> float:
        """Time from the first waypoint to the last, s."""
        return float(self.knots[-1])

    @staticmethod
    def evaluate(t, p, out):
        """r to snap and ψ to ψ̈ at ``t`` into ``out`` (18,)."""
        piecewise_polynomial(t, p.knots, p.coefficients, out)


_HEADERS = (["t", "x", "y", "z"], ["t", "x", "y", "z", "yaw"])


def _read_samples(path, max_bytes: int) -> np.ndarray:
    """The rows (t, x, y, z, ψ) of a trajectory CSV file, shape (K, 5); ψ = 0 if absent."""
    raw = read_capped(path, max_bytes, "CsvTrajectory(max_bytes=…) raises it")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path} is not valid UTF-8 at byte {exc.start}") from None
    reader = csv.reader(io.StringIO(text))
    try:
        rows = [(reader.line_num, row) for row in reader if row]
    except csv.Error as exc:
        raise ValueError(f"{path} line {reader.line_num}: {exc}") from None
    header = [c.strip().lower() for c in rows[0][1]] if rows else []
    if header not in _HEADERS:
        raise ValueError(f"{path} must start with the header t,x,y,z or t,x,y,z,yaw")
    samples = np.zeros((len(rows) - 1, 5))
    for k, (line, row) in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ValueError(f"{path} line {line}: expected {len(header)} columns, got {len(row)}")
        try:
            samples[k, : len(row)] = [float(c) for c in row]
        except ValueError:
            raise ValueError(
                f"{path} line {line}: {row} holds a value that is not a number"
            ) from None
        if not np.all(np.isfinite(samples[k])):
            raise ValueError(f"{path} line {line}: values must be finite, got {row}")
    if samples.shape[0] < 2:
        raise ValueError(f"{path} must have at least 2 rows of samples, got {samples.shape[0]}")
    steps = np.diff(samples[:, 0])
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise ValueError(
            f"{path} line {rows[k + 1][0]}: t must be strictly increasing, got "
            f"{samples[k, 0]:g} s after {samples[k - 1, 0]:g} s"
        )
    return samples


@trajectory
@dataclass(frozen=True, eq=False)
class CsvTrajectory:
    """The natural septic spline through the samples of a CSV file ``t,x,y,z[,yaw]``.

    The file (s, m, m, m, rad; a header row, then one sample a row) is read once
    here, from a regular file of at most ``max_bytes`` bytes; ψ is 0 without a
    ``yaw`` column. Between the samples the spline is C⁶ (see the module);
    outside [t_0, t_{K−1}] the end sample is held at rest.

    Parameters
    ----------
    path : str or path
        The CSV file.
    max_bytes : int
        Largest file read, bytes (default :data:`MAX_CSV_BYTES`).

    Attributes
    ----------
    samples : ndarray, shape (K, 5)
        The file's rows (t, x, y, z, ψ).
    knots : ndarray, shape (K,)
        Sample times, s.
    coefficients : ndarray, shape (8, K − 1, 4)
        Piece k of x, y, z, ψ in powers of (t − t_k), highest first.
    """

    path: object = field(metadata={"record": False})
    max_bytes: int = field(default=MAX_CSV_BYTES, metadata={"record": False})
    samples: np.ndarray = field(init=False, repr=False, metadata={"record": False})
    knots: np.ndarray = field(init=False, repr=False)
    coefficients: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import make_interp_spline

        limit = self.max_bytes
        if isinstance(limit, bool) or not isinstance(limit, int | np.integer) or limit < 1:
            raise ValueError(f"max_bytes must be an integer ≥ 1, got {limit!r}")
        try:
            samples = _read_samples(self.path, int(limit))
        except ValueError as exc:
            raise ValueError(f"path: {exc}") from None
        times = samples[:, 0]
        ends = [(k, np.zeros(4)) for k in range(4, DEGREE)]  # natural: derivatives 4 … 6 vanish
        with np.errstate(all="ignore"):  # an overflow is refused below, not warned about
            spline = make_interp_spline(times, samples[:, 1:], k=DEGREE, bc_type=(ends, ends))
            taylor = np.array(
                [spline(times[:-1], nu=n) / factorial(n) for n in range(DEGREE, -1, -1)]
            )
        if not np.all(np.isfinite(taylor)):
            raise ValueError(
                f"path: {self.path} has samples too close in time for a finite "
                f"spline (steps down to {np.diff(times).min():g} s)"
            )
        _frozen(self, samples=samples, knots=times, coefficients=taylor)

    @property
    def duration(self) -> float:
        """Time from the first sample to the last, s."""
        return float(self.knots[-1] - self.knots[0])

    @staticmethod
    def evaluate(t, p, out):
        """r to snap and ψ to ψ̈ at ``t`` into ``out`` (18,)."""
        piecewise_polynomial(t, p.knots, p.coefficients, out)


__all__ = [
    "MAX_CSV_BYTES",
    "CsvTrajectory",
    "MinimumSnap",
    "minimum_snap_coefficients",
    "piecewise_polynomial",
]
