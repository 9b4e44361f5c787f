"""Orbital elements and orbit-target vectors (two-body, inertial axes, SI units).

Targets are imposed on the angular-momentum vector h = r x v and the
eccentricity vector e = ((v^2 - mu/r) r - (r.v) v) / mu, which stay smooth and
well defined for circular and equatorial orbits, where the classical angles
(RAAN, argument of perigee) do not (Vallado, *Fundamentals of Astrodynamics*,
algorithm 9).
"""

import math

import casadi as ca
import numpy as np


def angular_momentum(r, v):
    """Specific angular momentum ``r x v`` (m^2/s); floats, numpy or CasADi."""
    return ca.cross(r, v) if isinstance(r, (ca.SX, ca.MX, ca.DM)) else np.cross(r, v)


def eccentricity_vector(r, v, mu):
    """Eccentricity vector ``((v.v - mu/|r|) r - (r.v) v) / mu``."""
    if isinstance(r, (ca.SX, ca.MX, ca.DM)):
        rn = ca.sqrt(ca.sumsqr(r))
        return ((ca.sumsqr(v) - mu / rn) * r - ca.dot(r, v) * v) / mu
    r, v = np.asarray(r, float), np.asarray(v, float)
    return ((v @ v - mu / np.linalg.norm(r)) * r - (r @ v) * v) / mu


def specific_energy(r, v, mu):
    """``v^2 / 2 - mu / |r|`` (J/kg)."""
    if isinstance(r, (ca.SX, ca.MX, ca.DM)):
        return 0.5 * ca.sumsqr(v) - mu / ca.sqrt(ca.sumsqr(r))
    return 0.5 * float(np.dot(v, v)) - mu / float(np.linalg.norm(r))


def perifocal_axes(inclination, raan, argument_of_perigee):
    """Unit vectors (P toward perigee, Q, W normal) of an orbit, inertial axes; angles in rad."""
    ci, si = math.cos(inclination), math.sin(inclination)
    cO, sO = math.cos(raan), math.sin(raan)
    cw, sw = math.cos(argument_of_perigee), math.sin(argument_of_perigee)
    P = np.array([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si])
    Q = np.array([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si])
    W = np.array([sO * si, -cO * si, ci])
    return P, Q, W


def elements_from_state(r, v, mu):
    """Classical elements of (r, v): dict with a (m), e, i, raan, argp, nu (rad)."""
    r, v = np.asarray(r, float), np.asarray(v, float)
    h = np.cross(r, v)
    e_vec = eccentricity_vector(r, v, mu)
    e = float(np.linalg.norm(e_vec))
    a = -mu / (2 * specific_energy(r, v, mu))
    hn = float(np.linalg.norm(h))
    i = math.acos(max(-1.0, min(1.0, h[2] / hn)))
    n = np.cross([0.0, 0.0, 1.0], h)
    nn = float(np.linalg.norm(n))
    raan = math.atan2(n[1], n[0]) % (2 * math.pi) if nn > 1e-12 * hn else 0.0
    node = n / nn if nn > 1e-12 * hn else np.array([1.0, 0.0, 0.0])
    w_hat = h / hn
    if e > 1e-12:
        argp = math.atan2(np.dot(np.cross(node, e_vec), w_hat), np.dot(node, e_vec))
        nu = math.atan2(np.dot(np.cross(e_vec, r), w_hat), np.dot(e_vec, r))
    else:
        argp = 0.0
        nu = math.atan2(np.dot(np.cross(node, r), w_hat), np.dot(node, r))
    return {"a": a, "e": e, "i": i, "raan": raan, "argp": argp % (2 * math.pi),
            "nu": nu % (2 * math.pi)}


def state_from_elements(a, e, i, raan, argp, nu, mu):
    """Inertial position (m) and velocity (m/s) from classical elements (angles in rad)."""
    p = a * (1 - e * e)
    P, Q, _ = perifocal_axes(i, raan, argp)
    rn = p / (1 + e * math.cos(nu))
    r = rn * (math.cos(nu) * P + math.sin(nu) * Q)
    v = math.sqrt(mu / p) * (-math.sin(nu) * P + (e + math.cos(nu)) * Q)
    return r, v


def orbit_target_vectors(a, e, i, raan, argp, mu):
    """Target h vector (m^2/s), e vector, and the in-plane axes (P, Q) of an orbit.

    Five independent conditions fix the orbit with the true anomaly free:
    h = h_target (3) and e.P, e.Q matching (2).
    """
    P, Q, W = perifocal_axes(i, raan, argp)
    h = math.sqrt(mu * a * (1 - e * e)) * W
    return h, e * P, P, Q
