"""The built-in ``backstepping`` law re-implemented as a user would, on the public protocol.

Eqs. (17) and (21) after ts, as printed: α = S⁻¹(Θ)Θ̇d − c1 z1,
τ = ω×Jω + J(α̇ − Sᵀ(Θ) z1 − (c2 + 1) z2), with z1 = Θ − Θd, z2 = ω − α and
α̇ = (d/dt S⁻¹) Θ̇d + S⁻¹ Θ̈d − c1 ż1. Plain scalar arithmetic, no package helpers.
"""

from dataclasses import dataclass, field

import numpy as np

import prescribed as ps


@ps.law
@dataclass(frozen=True)
class UserBackstepping:
    """Constant-gain backstepping (the paper's after-ts law), N·m."""

    c1: float = 5.0
    c2: float = 5.0
    inertia: np.ndarray = field(default_factory=lambda: np.diag([0.039, 0.039, 0.071]))

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        phi, theta = x[0], x[1]
        sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        w0, w1, w2 = x[3], x[4], x[5]
        # Θ̇ = S(Θ) ω
        tt = st / ct
        d0 = w0 + sf * tt * w1 + cf * tt * w2
        d1 = cf * w1 - sf * w2
        d2 = (sf * w1 + cf * w2) / ct
        z0, z1, z2 = phi - ref[0], theta - ref[1], x[2] - ref[2]
        e0, e1, e2 = d0 - ref[3], d1 - ref[4], d2 - ref[5]
        r0, r1, r2 = ref[3], ref[4], ref[5]
        a0, a1, a2 = ref[6], ref[7], ref[8]
        # α = S⁻¹ Θ̇d − c1 z1, S⁻¹ = [[1, 0, −sθ], [0, cφ, sφcθ], [0, −sφ, cφcθ]]
        c1 = p.c1
        al0 = r0 - st * r2 - c1 * z0
        al1 = cf * r1 + sf * ct * r2 - c1 * z1
        al2 = -sf * r1 + cf * ct * r2 - c1 * z2
        # α̇ = (d/dt S⁻¹) Θ̇d + S⁻¹ Θ̈d − c1 ż1
        ad0 = -ct * d1 * r2 + a0 - st * a2 - c1 * e0
        ad1 = -sf * d0 * r1 + (cf * ct * d0 - sf * st * d1) * r2 + cf * a1 + sf * ct * a2 - c1 * e1
        ad2 = -cf * d0 * r1 + (-sf * ct * d0 - cf * st * d1) * r2 - sf * a1 + cf * ct * a2 - c1 * e2
        # Sᵀ z1
        s0 = z0
        s1 = sf * tt * z0 + cf * z1 + sf / ct * z2
        s2 = cf * tt * z0 - sf * z1 + cf / ct * z2
        k = p.c2 + 1.0
        u0 = ad0 - s0 - k * (w0 - al0)
        u1 = ad1 - s1 - k * (w1 - al1)
        u2 = ad2 - s2 - k * (w2 - al2)
        J = p.inertia
        h0 = J[0, 0] * w0 + J[0, 1] * w1 + J[0, 2] * w2
        h1 = J[1, 0] * w0 + J[1, 1] * w1 + J[1, 2] * w2
        h2 = J[2, 0] * w0 + J[2, 1] * w1 + J[2, 2] * w2
        tau[0] = w1 * h2 - w2 * h1 + J[0, 0] * u0 + J[0, 1] * u1 + J[0, 2] * u2
        tau[1] = w2 * h0 - w0 * h2 + J[1, 0] * u0 + J[1, 1] * u1 + J[1, 2] * u2
        tau[2] = w0 * h1 - w1 * h0 + J[2, 0] * u0 + J[2, 1] * u1 + J[2, 2] * u2
