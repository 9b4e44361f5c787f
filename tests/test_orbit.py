"""Orbital-element helpers and orbit targets (round rotating Earth)."""

import math

import numpy as np
import pytest

from ascent_opt import load_problem
from ascent_opt.earth import launch_azimuth
from ascent_opt.models.orbit import (
    elements_from_state,
    orbit_target_vectors,
    perifocal_axes,
    state_from_elements,
)
from ascent_opt.problem import Target
from ascent_opt.validation import ProblemError

MU = 3.986012e14


@pytest.mark.parametrize("elements", [
    (24361140.0, 0.7308, 28.5, 269.8, 130.5, 57.3),   # Delta III target orbit
    (7000e3, 0.01, 98.0, 10.0, 250.0, 300.0),         # near-polar, retrograde
    (42164e3, 0.2, 5.0, 180.0, 0.5, 1.0),
])
def test_elements_round_trip(elements):
    """state_from_elements and elements_from_state invert each other to 1e-9."""
    a, e, i, raan, argp, nu = elements
    r, v = state_from_elements(a, e, *np.radians([i, raan, argp, nu]), MU)
    el = elements_from_state(r, v, MU)
    assert el["a"] == pytest.approx(a, rel=1e-10)
    assert el["e"] == pytest.approx(e, abs=1e-12)
    for key, ref in (("i", i), ("raan", raan), ("argp", argp), ("nu", nu)):
        assert math.degrees(el[key]) == pytest.approx(ref, abs=1e-8)


def test_circular_equatorial_elements_are_finite():
    """A circular equatorial orbit: RAAN and argument of perigee fall back to 0, the true
    anomaly is measured from x; nothing is NaN."""
    r, v = np.array([7e6, 0.0, 0.0]), np.array([0.0, math.sqrt(MU / 7e6), 0.0])
    el = elements_from_state(r, v, MU)
    assert el["e"] == pytest.approx(0.0, abs=1e-12)
    assert el["i"] == pytest.approx(0.0, abs=1e-12)
    assert all(math.isfinite(x) for x in el.values())


def test_target_vectors_are_consistent():
    """h = sqrt(mu a (1 - e^2)) W, e = e P, and (P, Q, W) is right-handed orthonormal."""
    P, Q, W = perifocal_axes(*np.radians([28.5, 269.8, 130.5]))
    np.testing.assert_allclose(np.cross(P, Q), W, atol=1e-15)
    np.testing.assert_allclose([P @ P, Q @ Q, W @ W, P @ Q], [1, 1, 1, 0], atol=1e-15)
    h, e_vec, _, _ = orbit_target_vectors(24361140.0, 0.7308, *np.radians([28.5, 269.8, 130.5]),
                                           MU)
    r, v = state_from_elements(24361140.0, 0.7308, *np.radians([28.5, 269.8, 130.5, 40.0]), MU)
    np.testing.assert_allclose(np.cross(r, v), h, rtol=1e-12)
    np.testing.assert_allclose(((v @ v - MU / np.linalg.norm(r)) * r - (r @ v) * v) / MU, e_vec,
                               atol=1e-12)


def test_launch_azimuth():
    """sin(Az) = cos(i) / cos(L): due East when i = L; 65 deg from 62.9 deg N."""
    assert launch_azimuth(28.5, 28.5) == pytest.approx(90.0, abs=1e-6)
    assert launch_azimuth(62.9, 65.0) == pytest.approx(
        math.degrees(math.asin(math.cos(math.radians(65)) / math.cos(math.radians(62.9)))))


def test_bad_orbit_targets_are_refused():
    """Perigee below the surface, and an inclination below the site latitude with no dogleg,
    are refused at load time with the field, the value and the fix."""
    with pytest.raises(ProblemError, match="perigee_altitude = -1000 m: the perigee is below"):
        Target(perigee_altitude=-1000.0, apogee_altitude=200e3)
    delta3 = load_problem("delta3")
    low = Target(semi_major_axis=6.0e6, eccentricity=0.01, inclination=28.5)
    with pytest.raises(ProblemError, match="puts the perigee .* below the surface"):
        delta3.replace(target=low)
    with pytest.raises(ProblemError, match=r"target.inclination = 20 deg is below the site "
                                           r"latitude 28.5 deg: not reachable by a direct"):
        delta3.replace(target=Target(perigee_altitude=200e3, apogee_altitude=200e3,
                                     inclination=20.0))
    with pytest.raises(ProblemError, match="eccentricity = 1.2: must lie in"):
        Target(semi_major_axis=7e6, eccentricity=1.2)
    with pytest.raises(ProblemError, match="orbit conditions need model = 'round'"):
        load_problem("ascent200").replace(target=Target(inclination=30.0))
