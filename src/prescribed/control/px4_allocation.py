"""PX4's control allocation for the rotors of eq. (3): normalisation and saturation flags.

PX4 (src/modules/control_allocator/ControlAllocation/ControlAllocationPseudoInverse.cpp)
allocates a normalised torque c with the pseudo-inverse of the actuator
effectiveness B, whose columns it rescales so that one unit of c is the same
for every airframe:

- roll and pitch columns: divided by s_rp = max over the two axes of
  ‖col‖ / √(n/2), n the number of rotors with a non-zero entry (|·| > 1e-3);
  each such rotor then takes ±1/√2 on the + configuration;
- yaw column: divided by its largest entry s_y (each rotor then takes ±1);
- thrust column: divided by the mean norm of its non-zero entries.

Since B · pinv(B) = I, one unit of normalised torque is 1/s N·m on that axis:
for eq. (3) with arm l, lift c_v, drag c_τ and squared-speed range
Δ = W_max² − W_min², that is √2 c_v l Δ in roll and pitch and 4 c_τ Δ in yaw
(5.93 and 2.57 N·m for the default rotors).

The actuator command of rotor i is u_i = (W_i² − W_min²)/Δ ∈ [0, 1]
(PX4's linear thrust model, THR_MDL_FAC = 0), so B is the torque and thrust
rows of eq. (3) times Δ. The rows of eq. (3) are orthogonal, so pinv(B) is
Bᵀ with each column divided by its row's squared norm, computed here in
closed form without arrays.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from ..model.rotors import GRAVITY
from .px4_blocks import FLT_EPSILON

#: PX4's threshold below which an entry of the allocation matrix counts as zero.
ZERO_ENTRY = 1e-3


@jit(inline="always")
def effectiveness(arm, lift, drag, span):
    """B: rows (thrust, roll, pitch, yaw) × rotors 1-4, per unit of actuator command.

    Eq. (3)'s mixer M times the squared-speed range Δ = ``span`` (rad²/s²);
    ``arm`` l in m, ``lift`` c_v in N·s²/rad², ``drag`` c_τ in N·m·s²/rad².
    Thrust in N, torques in N·m.
    """
    f, a, c = lift * span, lift * arm * span, drag * span
    return ((f, f, f, f), (0.0, -a, 0.0, a), (a, 0.0, -a, 0.0), (c, -c, c, -c))


@jit(inline="always")
def _row_norm2(row):
    return row[0] * row[0] + row[1] * row[1] + row[2] * row[2] + row[3] * row[3]


@jit(inline="always")
def _nonzero(row, norm2):
    count = 0
    for i in range(4):
        if abs(row[i] / norm2) > ZERO_ENTRY:
            count += 1
    return count


@jit(inline="always")
def allocation_scales(b):
    """PX4's column scales of pinv(B): (thrust, roll, pitch, yaw), roll = pitch = s_rp.

    Units: actuator command per N (thrust) or per N·m (torques).
    """
    n0, n1, n2, n3 = _row_norm2(b[0]), _row_norm2(b[1]), _row_norm2(b[2]), _row_norm2(b[3])
    # ‖col_k‖² of pinv(B) is 1/n_k for orthogonal rows
    roll = np.sqrt((1.0 / n1) / (0.5 * _nonzero(b[1], n1))) if _nonzero(b[1], n1) else 1.0
    pitch = np.sqrt((1.0 / n2) / (0.5 * _nonzero(b[2], n2))) if _nonzero(b[2], n2) else 1.0
    yaw = max(b[3][0], b[3][1], b[3][2], b[3][3]) / n3
    thrust_sum, thrust_count = 0.0, 0
    for i in range(4):
        entry = abs(b[0][i]) / n0
        thrust_sum += entry
        if entry > FLT_EPSILON:
            thrust_count += 1
    thrust = thrust_sum / thrust_count if thrust_count else 1.0
    rp = max(roll, pitch)
    return (thrust, rp, rp, yaw)


@jit(inline="always")
def torque_per_unit(b):
    """N·m per unit of normalised torque, (roll, pitch, yaw): 1/s per axis."""
    s = allocation_scales(b)
    return (1.0 / s[1], 1.0 / s[2], 1.0 / s[3])


@jit(inline="always")
def hover_command(b, thrust):
    """u_i at thrust ``thrust`` (N above the thrust at W_min) and zero torque: pinv(B) (F, 0)."""
    n0 = _row_norm2(b[0])
    return (
        b[0][0] / n0 * thrust,
        b[0][1] / n0 * thrust,
        b[0][2] / n0 * thrust,
        b[0][3] / n0 * thrust,
    )


@jit(inline="always")
def _mix_entry(row, norm2, scale):
    value = row / norm2 / scale
    return 0.0 if abs(value) < ZERO_ENTRY else value


@jit(inline="always")
def saturation_flags(b, hover, c0, c1, c2):
    """Per-axis saturation of the normalised torque c: +1, −1 or 0 each (roll, pitch, yaw).

    Allocate u = u_hover + mix_n c, clip u to [0, 1], and take the normalised
    torque achieved, s ⊙ (B u); an axis is saturated positively (negatively)
    when its unallocated part c − achieved exceeds FLT_EPSILON (is below
    −FLT_EPSILON) and the torque set-point as a whole was missed by more than
    1e-3 (‖c − achieved‖² ≥ 1e-6), as PX4's control allocator reports it
    (ControlAllocator.cpp, control_allocator_status) and mc_rate_control turns
    it into the rate controller's saturation flags (MulticopterRateControl.cpp).
    """
    s = allocation_scales(b)
    n1, n2, n3 = _row_norm2(b[1]), _row_norm2(b[2]), _row_norm2(b[3])
    a0 = a1 = a2 = 0.0
    for i in range(4):
        u = (
            hover[i]
            + _mix_entry(b[1][i], n1, s[1]) * c0
            + _mix_entry(b[2][i], n2, s[2]) * c1
            + _mix_entry(b[3][i], n3, s[3]) * c2
        )
        u = min(max(u, 0.0), 1.0)
        a0 += b[1][i] * u
        a1 += b[2][i] * u
        a2 += b[3][i] * u
    d0, d1, d2 = c0 - s[1] * a0, c1 - s[2] * a1, c2 - s[3] * a2
    if d0 * d0 + d1 * d1 + d2 * d2 < 1e-6:
        return (0.0, 0.0, 0.0)
    return (
        _sign_beyond(d0, FLT_EPSILON),
        _sign_beyond(d1, FLT_EPSILON),
        _sign_beyond(d2, FLT_EPSILON),
    )


@jit(inline="always")
def _sign_beyond(value, threshold):
    return 1.0 if value > threshold else (-1.0 if value < -threshold else 0.0)


@jit(inline="always")
def hover_thrust_above_min(mass, lift, speed_min):
    """m·g − 4 c_v W_min², N: the thrust the actuator commands must add at hover."""
    return mass * GRAVITY - 4.0 * lift * speed_min * speed_min
