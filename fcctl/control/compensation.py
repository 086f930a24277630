"""Compensation of the evasive motion of an asymmetrically arranged sensor, paper §4.2-§4.4.

All three revise the desired pose T_d computed by (7) before it is sent, as the paper writes
them: on its deviation from the reference pose T_r in the reference frame, φd − φr (the
rotation vector of R_rᵀ R_d) and xd − xr (the position of T_d in the frame of T_r); see
`fcctl.control.reference.deviation` and `displaced`. The band
factors use the norm of the vector quantities (rotation error, lateral deflection), so the
revision does not depend on the axes chosen. Stages are cumulative: 4.2 = (28),
4.3 = (28) + (29), 4.4 = (30) + (29).
"""

from __future__ import annotations

import numpy as np


def band(distance: float, width: float) -> float | None:
    """1 − distance/width inside the band, None outside it (the revision does not apply)."""
    return 1.0 - distance / width if distance < width else None


def inhibit_rotation(
    dphi: np.ndarray, delta: float, rotation_error: float, phi1: float
) -> np.ndarray:
    """(28): φd − φr := (φd − φr)·(1 − δ·(1 − |ᵃφ_a' − φ0|/φ1)) for |ᵃφ_a' − φ0| < φ1."""
    b = band(rotation_error, phi1)
    return dphi if b is None else dphi * (1.0 - delta * b)


def nominal_orientation(
    dphi: np.ndarray, delta: float, rotation_error: float, phi1: float, rotation_tcp_ref: np.ndarray
) -> np.ndarray:
    """(30): (28) and, in point-surface contact, a further turn by −ᵃφ_a'·δ·(1 − |…|/φ1), so
    that the real (deflected) tcp reaches the reference orientation, not the nominal one.

    Args:
        rotation_tcp_ref: measured rotational displacement ᵃφ_a' in reference axes [rad].
    """
    b = band(rotation_error, phi1)
    if b is None:
        return dphi
    return dphi * (1.0 - delta * b) - rotation_tcp_ref * (delta * b)


def inhibit_translation(
    dp: np.ndarray, delta: float, lateral_deflection: float, x1: float, pressing_ref: np.ndarray
) -> np.ndarray:
    """(29): xd − xr := (xd − xr)·(1 − δ·(1 − √(sx² + sy²)/x1)) for √(sx² + sy²) < x1.

    The revised components are those across the pressing direction (x and y when pressing
    along z, as in the paper); the component along it stays with the force control.

    Args:
        lateral_deflection: √(ˢx_s'² + ˢy_s'²), the sensor deflection across the pressing
            direction [m] (zero when the tcp carries no lateral force).
        pressing_ref: unit pressing direction in the reference frame.
    """
    b = band(lateral_deflection, x1)
    if b is None:
        return dp
    along = float(dp @ pressing_ref) * pressing_ref
    return along + (dp - along) * (1.0 - delta * b)
