"""Laws whose Python meaning a literal C translation gets wrong (one construct each)."""

from dataclasses import dataclass

import numpy as np
from numba import njit

import prescribed as ps


@ps.law(memory_size=1)
@dataclass(frozen=True)
class IntWidened:
    """``s = 0`` then ``s += <real>``: s is a real number from then on."""

    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        s = 0
        for i in range(3):
            s += x[i] - ref[i]
        n = 1
        if x[3] > 0.0:
            n = 0.5
        memory[0] += s
        for i in range(3):
            tau[i] = -p.kp * s * n - x[3 + i] + 0.01 * memory[0]


@ps.law
@dataclass(frozen=True)
class OrOperand:
    """``a or b`` and ``a and b`` are one of their operands, not a boolean."""

    kp: float = 2.0
    kd: float = 0.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        g = p.kp or 1.0
        h = p.kd or 0.5
        z = p.kd and 3.0
        w = x[0] > 0.0 or 0.25
        for i in range(3):
            tau[i] = -g * (x[i] - ref[i]) - h * x[3 + i] + z + w


@ps.law
@dataclass(frozen=True)
class NegativeIndex:
    """``ref[i - 1]`` with i = 0 reads ``ref[8]``; ``x[-1]`` reads ``x[5]``."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        v = (x[0], x[1], x[2])
        for i in range(3):
            tau[i] = -(x[i] - ref[i - 1]) - x[-1] + v[-1] + v[i - 2]


@ps.law
@dataclass(frozen=True)
class LoopVariable:
    """A loop variable read after its loop keeps its last value (2 after range(3))."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = 0.0
        tau[i] = x[i] - ref[i]
        k = 0
        for k in range(3):
            if x[k] > 0.5:
                break
        tau[0] += k
        for _unused in range(0):
            tau[1] += 100.0
        tau[1] += 0.5 * i
        tau[2] += 0.1 * i**2  # an integer, 4


@ps.law
@dataclass(frozen=True)
class GeneratedName:
    """A local named like the translator's own names (``a_n0``, ``tmp1``)."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        a_n0 = 0.5
        tmp1 = 0.25
        a = np.zeros(3)
        for i in range(3):
            a[i] = x[i] - ref[i]
        for i in range(3):
            tau[i] = -a_n0 * a[i] - tmp1 * x[3 + i]


@ps.law
@dataclass(frozen=True)
class NegativeRange:
    """``for j in range(-3, 0): tau[j] = …`` writes tau[0..2]."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for j in range(-3, 0):
            tau[j] = -(x[j + 3] - ref[j + 3]) - x[j]


@njit
def step(a):
    return 2.0 * a


@njit
def init(a):
    return a + 1.0


@ps.law
@dataclass(frozen=True)
class CNames:
    """Helpers named like the interface's functions, fields and locals named like C's
    keywords and macros."""

    EOF: float = 2.0
    NULL: float = 0.5
    stdin: float = 0.25

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        sinf = np.sin(x[0])
        expf = np.exp(-x[1] * x[1])
        double = 0.5
        errno = 1.0
        law_step = 0.125
        for i in range(3):
            tau[i] = (
                -step(p.EOF) * (x[i] - ref[i])
                - init(p.NULL) * x[3 + i]
                + sinf * expf * double * errno * p.stdin
                + law_step
            )


@ps.law
@dataclass(frozen=True)
class OrGain:
    """A PD law whose gains default through ``or`` (zero at rest, stable)."""

    kp: float = 2.0
    kd: float = 0.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        g = p.kp or 1.0
        h = p.kd or 0.5
        for i in range(3):
            tau[i] = -g * (x[i] - ref[i]) - h * (x[3 + i] - ref[3 + i])


MODE = 2  # module constants: Numba compiles them in, and prunes the branches they decide
VERBOSE = False


@ps.law
@dataclass(frozen=True)
class KnownBranches:
    """Branches decided by module constants: only the one taken is Python's meaning (a
    local made a real only in a pruned branch stays an integer, as Numba types it, so it
    can index), and ``numpy.fmod`` of reals keeps the dividend's sign."""

    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        n = 2
        if MODE == 1:
            n = 0.5  # pruned: n stays an integer
        if VERBOSE:
            n = n + 0.25
        elif MODE >= 2 and not VERBOSE:
            n = n - 1
        for i in range(3):
            wrapped = np.fmod(x[i] - ref[i] + 3.5, 2.0)  # keeps the sign of x - ref + 3.5
            tau[i] = -p.kp * wrapped * x[3 + n] - x[3 + i]
