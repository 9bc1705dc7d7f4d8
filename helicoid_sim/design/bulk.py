"""
The bulk's flow along the screw from the speed of its fill, and the error of a design target.

The single-grain assumption of throughput.py and inclined.py: every grain of the fill moves
along the axis at the one grain's (steady or mean) axial speed v_a, so

    volume flow Q = fill_factor pi (R^2 - r_shaft^2) v_a          (m^3/s; x 3600 for m^3/h)
    mass flow     = bulk_density Q                                  (kg/s; x 3.6 for t/h)
    drive power per metre of screw = P_blade/m x bulk_density fill_factor pi (R^2 - r_shaft^2)

"""

import math

from ..core.params import Params

SECONDS_PER_HOUR = 3600.0


class DesignError(ValueError):
    """No blade speed meets the target: the message says why, in one line."""


def annulus_area(params: Params) -> float:
    """Return pi (R^2 - r_shaft^2) (m^2): the cross-section between shaft and casing."""
    return math.pi * (params.blade.outer_radius ** 2 - params.shaft_radius ** 2)


def mass_per_height(params: Params) -> float:
    """Return the grain's mass per metre of screw (kg/m): bulk density x fill x annulus."""
    return params.bulk.bulk_density * params.bulk.fill_factor * annulus_area(params)


def flows(params: Params, axial_speed: float, blade_power: float) -> dict:
    """
    Return volume_flow (m^3/h), mass_flow (t/h) and drive_power_per_height (W/m).

    From the speed (m/s) at which the fill moves along the axis and the blade's power per
    unit mass (W/kg), as the module docstring has them; no flow where axial_speed <= 0.

    """
    flow = (annulus_area(params) * params.bulk.fill_factor * max(axial_speed, 0.0) *
            SECONDS_PER_HOUR)
    known = math.isfinite(axial_speed)
    return {'volume_flow': flow if known else math.nan,
            'mass_flow': flow * params.bulk.bulk_density / 1000.0 if known else math.nan,
            'drive_power_per_height': blade_power * mass_per_height(params)}
