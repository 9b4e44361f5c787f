"""Final conditions of an ascent as smooth expressions: state targets on either model,
orbit targets (inclination, perigee/apogee, full elements) on the round Earth."""

import math

import casadi as ca
import numpy as np

from . import orbit


def final_conditions(problem, model, x, scale):
    """Target conditions as ``(name, expr, lower, upper, reference, unit)``, SI units (the
    model's :meth:`target_conditions`)."""
    return model.target_conditions(problem, x, scale)


def _adder(out):
    def add(field_name, expr, value, ref, unit, to_si=1.0):
        if value is None:
            return
        lo, hi = (value, value) if np.isscalar(value) else value
        out.append((f"final {field_name.replace('_', ' ')} misses target.{field_name}", expr,
                    lo * to_si, hi * to_si, ref, unit))
    return add


def flat_conditions(problem, model, x, scale):
    """State targets of the flat model: altitude, speed, flight-path angle."""
    tg, out = problem.target, []
    add = _adder(out)
    speed, altitude = model.speed_altitude(x)
    add("altitude", altitude, tg.altitude, scale[model.index("h")], "m")
    add("speed", speed, tg.speed, scale[model.index("V")], "m/s")
    add("flight_path_angle", x[model.index("gamma")], tg.flight_path_angle, 1.0, "rad",
        math.pi / 180)
    V, gam = x[model.index("V")], x[model.index("gamma")]
    add("vx", V * ca.cos(gam), tg.vx, scale[model.index("V")], "m/s")
    add("vy", V * ca.sin(gam), tg.vy, scale[model.index("V")], "m/s")
    return out


def cartesian_conditions(problem, model, x, scale):
    """State targets of the Cartesian flat model (by its roles): altitude, speed,
    flight-path angle (as sin gamma = vy / V), vx, vy."""
    tg, out = problem.target, []
    add = _adder(out)
    speed, altitude = model.speed_altitude(x)
    ih, ivx, ivy = model._roles()
    vx, vy = x[ivx], x[ivy]
    v_ref = max(scale[ivx], scale[ivy])
    add("altitude", altitude, tg.altitude, scale[ih], "m")
    add("speed", speed, tg.speed, v_ref, "m/s")
    if tg.flight_path_angle is not None:
        value = tg.flight_path_angle
        lo, hi = (value, value) if np.isscalar(value) else value
        out.append(("final flight path angle misses target.flight_path_angle", vy / speed,
                    math.sin(math.radians(lo)), math.sin(math.radians(hi)), 1.0, "(sin)"))
    add("vx", vx, tg.vx, v_ref, "m/s")
    add("vy", vy, tg.vy, v_ref, "m/s")
    return out


def round_conditions(problem, model, x, scale):
    """State and orbit targets on the round Earth, from (r, v) inertial."""
    tg, out = problem.target, []
    add = _adder(out)
    speed, altitude = model.speed_altitude(x)
    mu, R = problem.earth.mu, problem.earth.radius
    vc = math.sqrt(mu / R)
    r, v = x[0:3], x[3:6]
    add("altitude", altitude, tg.altitude, 0.1 * R, "m")
    add("speed", speed, tg.speed, vc, "m/s")
    if tg.flight_path_angle is not None:  # inertial: sin(gamma) = r.v / (|r| |v|)
        value = tg.flight_path_angle
        lo, hi = (value, value) if np.isscalar(value) else value
        out.append(("final flight path angle misses target.flight_path_angle",
                    ca.dot(r, v) / (ca.norm_2(r) * speed), math.sin(math.radians(lo)),
                    math.sin(math.radians(hi)), 1.0, "(sin)"))
    h = orbit.angular_momentum(r, v)
    e_vec = orbit.eccentricity_vector(r, v, mu)
    if tg.raan is not None:  # the whole orbit: h vector and the in-plane e vector
        h_t, e_t, P, Q = orbit.orbit_target_vectors(
            tg.semi_major_axis, tg.eccentricity, math.radians(tg.inclination),
            math.radians(tg.raan), math.radians(tg.argument_of_perigee), mu)
        for k, axis in enumerate("xyz"):
            out.append((f"final angular momentum h_{axis} misses the target orbit", h[k],
                        h_t[k], h_t[k], R * vc, "m^2/s"))
        out.append(("final eccentricity vector (along perigee) misses the target orbit",
                    ca.dot(e_vec, ca.DM(P)), tg.eccentricity, tg.eccentricity, 1.0, ""))
        out.append(("final eccentricity vector (normal to perigee) misses the target orbit",
                    ca.dot(e_vec, ca.DM(Q)), 0.0, 0.0, 1.0, ""))
        return out
    if tg.inclination is not None:  # cos i = h_z / |h|
        ci = math.cos(math.radians(tg.inclination))
        out.append(("final inclination misses target.inclination", h[2] / ca.norm_2(h), ci, ci,
                    1.0, "(cos)"))
    if tg.perigee_altitude is not None and tg.perigee_altitude == tg.apogee_altitude:
        # circular: energy and |h| have parallel gradients there; use radius, speed, r.v = 0
        rc = R + tg.perigee_altitude
        out.append(("final radius misses the circular target orbit", ca.norm_2(r), rc, rc,
                    0.1 * R, "m"))
        out.append(("final speed misses the circular orbit speed", speed,
                    math.sqrt(mu / rc), math.sqrt(mu / rc), vc, "m/s"))
        out.append(("final flight-path angle misses the circular orbit (r.v = 0)",
                    ca.dot(r, v) / (ca.norm_2(r) * speed), 0.0, 0.0, 1.0, "(sin)"))
    elif tg.semi_major_axis is not None or tg.perigee_altitude is not None:
        if tg.semi_major_axis is not None:
            a, e = tg.semi_major_axis, tg.eccentricity
        else:
            rp, ra = R + tg.perigee_altitude, R + tg.apogee_altitude
            a, e = 0.5 * (rp + ra), (ra - rp) / (ra + rp)
        energy = orbit.specific_energy(r, v, mu)
        out.append(("final orbital energy misses the target orbit", energy, -mu / (2 * a),
                    -mu / (2 * a), vc * vc, "J/kg"))
        h2 = mu * a * (1 - e * e)
        out.append(("final angular momentum misses the target orbit", ca.sumsqr(h), h2, h2,
                    (R * vc) ** 2, "m^4/s^2"))
    return out
