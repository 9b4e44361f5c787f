"""The body flown from (the Earth, the Moon, Mars or a custom one: radius, gravity,
rotation) and the launch site.

Stengel, MAE 342, "Effect of launch site on launch velocity":
``Delta V_launch ~ Omega R cos L cos beta`` with beta the launch azimuth from East.
"""

import math
from dataclasses import dataclass

import numpy as np

from .models import gravity
from .validation import (
    ProblemError,
    finite,
    in_range,
    non_negative,
    plain_numbers,
    positive,
    show,
)

#: Presets of `Body` by name: radius R (m), gravitational parameter mu (m^3/s^2), rotation
#: rate Omega (rad/s). Earth: the lecture's constants (R the WGS-84 equatorial radius). Moon
#: and Mars: D. R. Williams, NASA Space Science Data Coordinated Archive, "Moon Fact Sheet"
#: and "Mars Fact Sheet" (nssdc.gsfc.nasa.gov/planetary/factsheet): GM 4902.8 and
#: 42828 km^3/s^2, volumetric mean radius 1737.4 and 3389.5 km, sidereal rotation period
#: 655.720 h and 24.6229 h (Omega = 2 pi / period).
BODIES = {
    "earth": (gravity.R_EARTH, gravity.MU_EARTH, gravity.OMEGA_EARTH),
    "moon": (1737.4e3, 4.9028e12, 2.0 * math.pi / (655.720 * 3600.0)),
    "mars": (3389.5e3, 4.2828e13, 2.0 * math.pi / (24.6229 * 3600.0)),
}

#: The atmosphere model each preset flies in when the problem file gives none.
BODY_ATMOSPHERES = {"earth": "exponential", "moon": "none", "mars": "mars"}

BODY_NAMES = (*BODIES, "custom")


@dataclass(frozen=True)
class Body:
    """The planet or moon flown from: its constants, SI units (``Earth`` is the same class).

    A preset by ``name`` (``"earth"``, ``"moon"``, ``"mars"``) fills what is left out; a
    ``"custom"`` body gives at least ``radius`` and ``mu``.

    Parameters
    ----------
    radius : float
        Mean radius R (m); altitude is ``|r| - R`` (spherical body). Default: the preset's
        (Earth 6378137, Moon 1737400, Mars 3389500).
    mu : float
        Gravitational parameter (m^3/s^2). Default: the preset's (Earth 3.986e14, Moon
        4.9028e12, Mars 4.2828e13).
    rotation_rate : float
        Spin rate Omega about +z (rad/s). Default: the preset's (Earth 7.29e-5, Moon
        2.6617e-6, Mars 7.0882e-5; 0 for a custom body).
    g0 : float
        Standard gravity (m/s^2) that converts Isp to exhaust velocity, ``c = Isp g0``, and
        the unit of load factors: 9.80665 by definition on every body (the Moon and Mars
        refuse another value). An Earth problem may round it (the lecture's 9.807, which is
        then also its surface gravity); a custom nondimensional problem may set its unit.
    j2 : float
        Oblateness coefficient used by the round model (0 disables it).
    name : {"earth", "moon", "mars", "custom"}
        The preset whose constants and atmosphere are the defaults.
    surface_gravity : float
        Gravity at the surface (m/s^2): the flat model's constant gravity and the weight of
        the lift-off thrust-to-weight check. Default: g0 on the Earth, ``mu / R^2`` on the
        other bodies (Moon 1.624, Mars 3.728).
    """

    radius: float | None = None
    mu: float | None = None
    rotation_rate: float | None = None
    g0: float = gravity.G0_STANDARD
    j2: float = 0.0
    name: str = "earth"
    surface_gravity: float | None = None

    def __post_init__(self):
        name = self.name  # checked by hand: a Problem's own "name" is another key
        if not isinstance(name, str) or name not in BODY_NAMES:
            raise ProblemError(f"body.name = {show(name)}: must be one of "
                               + ", ".join(map(repr, BODY_NAMES)))
        where = "earth" if name == "earth" else "body"
        if name == "custom":
            missing = [k for k in ("radius", "mu") if getattr(self, k) is None]
            if missing:
                raise ProblemError(f"body.name = 'custom' needs body.{missing[0]}: give the "
                                   "radius (m) and mu (m^3/s^2) of a custom body, or name a "
                                   f"preset ({', '.join(BODIES)})")
        preset = BODIES.get(name, (None, None, 0.0))
        for key, value in zip(("radius", "mu", "rotation_rate"), preset, strict=True):
            if getattr(self, key) is None:
                object.__setattr__(self, key, value)
        positive(f"{where}.radius", self.radius, "m")
        positive(f"{where}.mu", self.mu, "m^3/s^2")
        finite(f"{where}.rotation_rate", self.rotation_rate, "rad/s")
        positive(f"{where}.g0", self.g0, "m/s^2")
        if name in ("moon", "mars") and self.g0 != gravity.G0_STANDARD:
            raise ProblemError(
                f"body.g0 = {show(self.g0)} m/s^2 on {name}: g0 is the standard gravity that "
                f"converts Isp to mass flow, {gravity.G0_STANDARD} m/s^2 on every body; the "
                f"gravity of {name} is body.surface_gravity (default mu / R^2 = "
                f"{self.mu / self.radius**2:.4g} m/s^2); remove g0")
        non_negative(f"{where}.j2", self.j2)
        if self.surface_gravity is None:
            default = self.g0 if name == "earth" else self.mu / self.radius**2
            object.__setattr__(self, "surface_gravity", default)
        positive(f"{where}.surface_gravity", self.surface_gravity, "m/s^2")
        plain_numbers(self, ("radius", "mu", "rotation_rate", "g0", "j2", "surface_gravity"))

    @property
    def atmosphere_model(self):
        """Name of the atmosphere model the body has when none is given (None for a custom
        body, which needs one given)."""
        return BODY_ATMOSPHERES.get(self.name)


#: The Earth: `Body` with ``name = "earth"`` (its default), the ``[earth]`` table.
Earth = Body

#: The default body: the Earth with the lecture's constants.
EARTH = Body()


@dataclass(frozen=True)
class LaunchSite:
    """Launch site and launch direction.

    Parameters
    ----------
    latitude, longitude : float
        Geocentric latitude L and longitude (deg).
    altitude : float
        Pad altitude above the spherical Earth (m).
    azimuth : float
        Launch azimuth (deg, clockwise from North; 90 = due East). The lecture's
        beta (from East) is ``90 - azimuth``.
    """

    latitude: float = 0.0
    longitude: float = 0.0
    altitude: float = 0.0
    azimuth: float = 90.0

    def __post_init__(self):
        in_range("site.latitude", self.latitude, -90.0, 90.0, "deg")
        in_range("site.longitude", self.longitude, -360.0, 360.0, "deg")
        non_negative("site.altitude", self.altitude, "m")
        in_range("site.azimuth", self.azimuth, -360.0, 360.0, "deg")
        plain_numbers(self, ("latitude", "longitude", "altitude", "azimuth"))


def launch_site_velocity(latitude: float, azimuth: float, earth: Body = EARTH) -> float:
    """Speed the Earth's rotation lends along the launch azimuth (m/s).

    ``Omega R cos L cos beta`` (lecture), beta = 90 deg - azimuth: 465 m/s at the
    equator due East for Omega = 7.29e-5 rad/s, R = 6378 km; negative when
    launching westward.
    """
    lat = math.radians(latitude)
    beta = math.radians(90.0 - azimuth)
    return earth.rotation_rate * earth.radius * math.cos(lat) * math.cos(beta)


def launch_azimuth(latitude, inclination):
    """Azimuth (deg from North) of a direct ascent into an orbit of ``inclination`` (deg)
    from ``latitude`` (deg), ascending pass: ``sin(Az) = cos(i) / cos(L)`` (non-rotating
    Earth; Vallado eq. 6-19)."""
    ratio = math.cos(math.radians(inclination)) / math.cos(math.radians(latitude))
    return math.degrees(math.asin(max(-1.0, min(1.0, ratio))))


def local_frame(latitude, longitude):
    """Unit vectors (up, east, north) at a site, Earth-centred inertial axes at t = 0."""
    lat, lon = math.radians(latitude), math.radians(longitude)
    up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.cross(up, east)
    return up, east, north


def pad_state(site, earth=EARTH):
    """Inertial position (m) and velocity (m/s) of a vehicle at rest on the pad at t = 0.

    Position ``(R + h) [cos L cos lam, cos L sin lam, sin L]`` (lecture); velocity
    ``Omega x r``.
    """
    up, _, _ = local_frame(site.latitude, site.longitude)
    r = (earth.radius + site.altitude) * up
    v = np.cross([0.0, 0.0, earth.rotation_rate], r)
    return r, v
