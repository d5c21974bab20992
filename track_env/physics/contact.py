"""Wheel–rail normal contact: nonlinear Hertz spring with wheel lift-off.

p = (δz / G)^{3/2} for δz > 0 and p = 0 otherwise, with the compression
δz = z_w − z_r(x_w) − η(x_w) (downward positive: wheel lower than the rail top compresses the
contact; η > 0 is a dip in the rail top). G = 3.86·R^−0.115 × 10⁻⁸ m/N^{2/3} for a worn tread
(Zhai, *Vehicle–Track Coupled Dynamics*; physics/README.md §2).
"""

from __future__ import annotations

import math


def hertz_coefficient(wheel_radius: float, scale: float = 1.0) -> float:
    """Hertz contact coefficient G [m/N^{2/3}] for a worn tread of radius ``wheel_radius`` [m]."""
    return scale * 3.86e-8 * wheel_radius**-0.115


def hertz_force(compression: float, g: float) -> float:
    """Contact force [N] for a compression [m]; zero when the wheel lifts off."""
    if compression <= 0.0:
        return 0.0
    return (compression / g) ** 1.5


def hertz_compression(force: float, g: float) -> float:
    """Compression [m] that carries ``force`` [N] (inverse of :func:`hertz_force`)."""
    return g * max(force, 0.0) ** (2.0 / 3.0)


def hertz_stiffness(force: float, g: float) -> float:
    """Tangent contact stiffness dp/dδz = 1.5·p^{1/3}/G at ``force`` [N/m]."""
    return 1.5 * math.copysign(abs(force) ** (1.0 / 3.0), force) / g
