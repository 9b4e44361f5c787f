"""Load-time refusal of problems no flight can meet: limits below what the start already
imposes, and targets beyond the vehicle's ideal delta-v.

Each check is a provable bound, so a refusal is certain (a problem passing them may still be
infeasible; the optimizer finds that out). The numbers at the start come from the problem's
own model Function (its ``thrust``, ``drag``, ``dynamic_pressure`` outputs), evaluated at the
initial state; none of the physics is written a second time here.

- **Load factor at the start.** The sensed force at t = 0 is the thrust plus the
  aerodynamic force; the thrust is at least that of the lowest throttle the first stage
  allows (``min_throttle``; 1 for a stage that does not throttle) and the aerodynamic force
  is at most drag + q S C_N_alpha, so ``n(0) >= (T_min - D - q S C_N_alpha) / (m0 g0)``,
  for the total and the axial load factor alike.
- **Climbing against gravity.** With a sensed acceleration of at most ``n_max g0`` below
  the gravity g of every altitude up to the target's (on the flat models), the vertical
  speed falls at ``g - n_max g0`` or faster: the flight rises at most ``vy0^2 / (2 (g -
  n_max g0))`` above its start; from rest, not at all (on the round Earth, leaving the pad
  needs ``n g0`` above the pad's gravity less the centripetal ``v^2 / r`` of its rotation).
- **Dynamic pressure.** ``q(0)`` of the initial state; and, where a free-steered flight
  first rises to ``initial.tower_speed`` V_t on the flat models, at least ``rho(h_hi) V_t^2
  / 2``, with h_hi the highest altitude at which the rise can reach V_t: its acceleration is
  at least that of the lowest throttle at the lift-off mass, less gravity and the largest
  aerodynamic force the limit itself allows (``q_max S (C_D,max + C_N_alpha)``).
- **Ideal delta-v.** The work of the thrust per unit mass is at most ``|T/m| V``, the
  aerodynamic work at most 0 in calm air: with ``phi = V^2 / 2 + U(h) - U(0)`` (U the
  gravitational potential; phi >= V^2 / 2 above the ground) ``d sqrt(2 phi) / dt <= T / m``,
  so ``sqrt(2 phi_f) - sqrt(2 phi_0)`` is at most the ideal delta-v, sum of ``c ln(m0 /
  mf)`` over the stages (c = T_vac / mdot, the vacuum exhaust speed). The target's least
  phi_f uses the lower ends of its speed and altitude (or the orbit's energy). A wind or the
  rotating air of the round Earth can do some positive work, and J2 changes the potential
  slightly: the check refuses only beyond ``DELTA_V_MARGIN``.
"""

import math

import numpy as np

from .validation import ProblemError

#: Relative excess of the least delta-v over the ideal delta-v refused (the bound neglects
#: the work of winds and of the rotating air and the J2 term of the potential: well below
#: this).
DELTA_V_MARGIN = 0.02

_START_OUTPUTS = ("thrust", "drag", "dynamic_pressure")

#: The models whose equations the bounds are derived from.
BUNDLED_MODELS = ("flat", "cartesian", "round")


def check_reachable(problem):
    """Raise ProblemError naming the field, its value and the bound if a limit or the
    target of ``problem`` can certainly not be met (see the module docstring). The bounds
    assume the bundled models' physics; a model of the user's own is not checked."""
    if problem.model not in BUNDLED_MODELS:
        return
    start = _start(problem)
    if start is not None:
        _check_start_load_factor(problem, start)
        _check_start_dynamic_pressure(problem, start)
        _check_tower_dynamic_pressure(problem, start)
    _check_climb(problem)
    _check_delta_v(problem)


# ---------------------------------------------------------------- the start


def _start(problem):
    """``{output: value}`` of the model at the initial state with the thrust up at the lowest
    throttle the first stage allows, with that throttle ``"eta"`` and the lift-off
    ``"mass"`` (kg); None if no limit needs it or the model lacks the outputs."""
    lim = problem.limits
    if all(math.isinf(v) for v in (lim.max_load_factor, lim.max_axial_load_factor,
                                    lim.max_dynamic_pressure)):
        return None
    from .models import dynamics
    from .models.signals import names

    stage = problem.vehicle.stages[0]
    model = dynamics.MODELS[problem.model](problem, stage.drag_coefficient)  # as solve's
    outputs = names(model.outputs)
    if any(o not in outputs for o in _START_OUTPUTS) or "throttle" not in names(model.controls):
        return None
    eta = float(stage.min_throttle)
    x0 = model.initial_state(problem)
    _, u = model.vertical_state(x0)
    u[model.control_index("throttle")] = eta
    p = model.stage_parameters(stage, problem.earth.g0)
    try:
        values = model.f(t=0.0, x=x0, u=u, p=p)
    except RuntimeError:  # a model that cannot be evaluated there: the solve will say why
        return None
    out = {o: float(values[o]) for o in _START_OUTPUTS}
    return {**out, "eta": eta, "mass": float(problem.vehicle.liftoff_mass)}


def _up(x, digits=4):
    """``x`` rounded up to ``digits`` significant digits, as text (a limit set to it passes)."""
    if x <= 0 or not math.isfinite(x):
        return f"{x:g}"
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(x)))
    return f"{math.ceil(x * scale - 1e-9) / scale:g}"


def _aero_slope(stage):
    """Largest aerodynamic force per dynamic pressure (m^2): S (C_D,max + C_N_alpha), the
    drag coefficient's largest value (a table's interpolation never leaves its values) and
    the normal force at 90 deg angle of attack."""
    cd = stage.drag_coefficient
    cd_max = float(cd) if np.isscalar(cd) else float(np.max(np.asarray(cd, float)[:, 1]))
    return stage.reference_area * (abs(cd_max) + abs(stage.lift_curve_slope))


def _throttle_words(problem, eta):
    stage = problem.vehicle.stages[0]
    how = (f"min_throttle = {eta:g}" if eta < 1.0 else "full throttle: it does not throttle")
    return f"stage {stage.name!r} at its lowest throttle ({how})"


def _check_start_load_factor(problem, start):
    """n(0) >= (T_min - D - q S C_N_alpha) / (m0 g0), for both load factors."""
    stage = problem.vehicle.stages[0]
    weight = start["mass"] * problem.earth.g0
    aero = start["drag"] + start["dynamic_pressure"] * stage.reference_area * abs(
        stage.lift_curve_slope)
    least = (start["thrust"] - aero) / weight
    for field in ("max_load_factor", "max_axial_load_factor"):
        limit = getattr(problem.limits, field)
        if limit < least:
            raise ProblemError(
                f"limits.{field} = {limit:g}: below {_up(least)}, the least load factor at "
                f"the start (thrust of {_throttle_words(problem, start['eta'])}, "
                f"{start['thrust']:.4g} N, over m0 g0 = {weight:.4g} N, the lift-off mass "
                f"times standard gravity); "
                f"no flight meets it: raise the limit to {_up(least)} or more, or lower the "
                "thrust")


def _check_start_dynamic_pressure(problem, start):
    """q(0) of the initial state (0 at rest in calm air)."""
    q0, limit = start["dynamic_pressure"], problem.limits.max_dynamic_pressure
    if limit < q0:
        raise ProblemError(
            f"limits.max_dynamic_pressure = {limit:g} Pa: below {q0:.5g} Pa, the dynamic "
            f"pressure of the initial state (initial.speed = {problem.initial.speed:g} m/s at "
            f"{problem.initial.altitude:g} m); no flight meets it: raise the limit or start "
            "slower")


def _straight_up(problem, h, speed):
    """The flat model's outputs (first stage, engine off) climbing straight up at altitude
    h (m) and ``speed`` (m/s)."""
    from .models import dynamics

    stage = problem.vehicle.stages[0]
    model = dynamics.MODELS[problem.model](problem, stage.drag_coefficient)
    x = np.array(model.initial_state(problem), dtype=float)
    if isinstance(model, dynamics.FlatModel):
        x[model.index("V")], x[model.index("gamma")], x[model.index("h")] = speed, math.pi / 2, h
    else:  # the Cartesian model
        ih, ivx, ivy = model._roles()
        x[ih], x[ivx], x[ivy] = h, 0.0, speed
    return model.f(t=0.0, x=x, u=np.zeros(model.nu),
                   p=model.stage_parameters(stage, problem.earth.g0))


def _gravity(problem, h):
    """Gravity (m/s^2) the flat model applies at altitude h (m): its ``gravity_loss_rate``
    (g sin gamma) in a climb straight up."""
    return float(_straight_up(problem, h, 1e3)["gravity_loss_rate"])


def _check_tower_dynamic_pressure(problem, start):
    """q when a steered flat-model flight leaves its tower at ``initial.tower_speed``."""
    ini, limit = problem.initial, problem.limits.max_dynamic_pressure
    if (problem._orbital or math.isinf(limit) or ini.tower_speed <= 0
            or problem.steering not in ("free", "linear_tangent")):
        return
    stage = problem.vehicle.stages[0]
    h0, vt = ini.altitude, ini.tower_speed
    accel = ((start["thrust"] - limit * _aero_slope(stage)) / start["mass"]
             - _gravity(problem, h0))
    if accel <= 0:
        return  # the rise may be as slow as it likes: no altitude bound
    h_hi = h0 + (vt**2 - ini.speed**2) / (2.0 * accel)
    q = float(_straight_up(problem, h_hi, vt)["dynamic_pressure"])
    if limit < q:
        raise ProblemError(
            f"limits.max_dynamic_pressure = {limit:g} Pa: below {q:.5g} Pa, the least "
            f"dynamic pressure where the flight leaves its tower at initial.tower_speed = "
            f"{vt:g} m/s (at {h_hi:.4g} m at most, accelerating at {accel:.3g} m/s^2 or more "
            f"with {_throttle_words(problem, start['eta'])}); no flight meets it: raise the "
            "limit or lower tower_speed")


# ---------------------------------------------------------------- climbing


def _lower(value):
    """The lower end of a target quantity (a number or (lower, upper)), or None."""
    if value is None:
        return None
    return float(value[0]) if isinstance(value, tuple) else float(value)


def _check_climb(problem):
    """A sensed acceleration below gravity cannot climb far (see the module docstring)."""
    n = problem.limits.max_load_factor
    if math.isinf(n):
        return
    g0 = problem.earth.g0
    if problem._orbital:
        _check_pad_climb(problem, n)
        return
    ini = problem.initial
    if ini.speed == 0 and ini.altitude <= 0:  # at rest on the flat models' ground (h >= 0)
        g = _gravity(problem, ini.altitude)
        if n * g0 <= g:
            raise ProblemError(
                f"limits.max_load_factor = {n:g}: a sensed acceleration of at most "
                f"{n * g0:.4g} m/s^2 does not exceed gravity ({g:.4g} m/s^2): the vehicle "
                f"cannot lift off; raise the limit above {_up(g / g0)}")
        return
    target = _lower(problem.target.altitude)
    if target is None or target <= ini.altitude:
        return
    g = _gravity(problem, target)  # the least gravity below the target altitude
    if n * g0 >= g:
        return
    vy0 = max(ini.speed * math.sin(math.radians(ini.flight_path_angle)), 0.0)
    rise = vy0**2 / (2.0 * (g - n * g0))
    if target - ini.altitude > rise:
        raise ProblemError(
            f"limits.max_load_factor = {n:g}: a sensed acceleration of at most {n * g0:.4g} "
            f"m/s^2 is below gravity ({g:.4g} m/s^2 or more up to {target:g} m), so the flight "
            f"rises at most {rise:.4g} m above its start (vertical speed {vy0:.4g} m/s); "
            f"target.altitude = {target:g} m is not reachable: raise the limit above "
            f"{_up(g / g0)}")


def _check_pad_climb(problem, n):
    """Leaving the pad of the round Earth: the sensed acceleration must exceed the pad's
    gravity (the model's, J2 included) less the centripetal ``v^2 / r`` of the pad's
    rotation and any upward aerodynamic force (a wind's lift on the vehicle standing with
    its thrust up, the most upward it can be)."""
    from .models import dynamics

    stage = problem.vehicle.stages[0]
    model = dynamics.MODELS[problem.model](problem, stage.drag_coefficient)
    if not isinstance(model, dynamics.RoundModel):
        return
    x0 = model.initial_state(problem)
    _, u = model.vertical_state(x0)
    u[model.control_index("throttle")] = 0.0
    try:
        values = model.f(t=0.0, x=x0, u=u, p=model.stage_parameters(stage, problem.earth.g0))
    except RuntimeError:
        return
    # the throttle-0 thrust of the back-pressure law (-p A_e, along u) is not the vehicle's
    up = model.up_component(np.asarray(values["xdot"]).ravel(), x0)
    up -= float(values["thrust"]) / problem.vehicle.liftoff_mass
    r, v = float(np.linalg.norm(x0[0:3])), float(np.linalg.norm(x0[3:6]))
    need = -up - v**2 / r
    if n * problem.earth.g0 <= need:
        raise ProblemError(
            f"limits.max_load_factor = {n:g}: a sensed acceleration of at most "
            f"{n * problem.earth.g0:.4g} m/s^2 is below the pad's gravity less its rotation's "
            f"centripetal acceleration ({need:.4g} m/s^2): the vehicle cannot lift off; raise "
            f"the limit above {_up(need / problem.earth.g0)}")


# ---------------------------------------------------------------- delta-v


def ideal_delta_v(problem):
    """Sum over the stages of the rocket equation's ``Isp_vac g0 ln(m_ignition / m_burnout)``
    (m/s)."""
    from .models.propulsion import rocket_equation_delta_v

    veh, g0 = problem.vehicle, problem.earth.g0
    total = 0.0
    for k, stage in enumerate(veh.stages):
        m0 = veh.mass_at_ignition(k)
        burnout = veh.burnout_mass(k)
        if burnout <= 0:
            return math.inf  # nothing left at burn-out: no bound
        total += rocket_equation_delta_v(stage.isp_vac, g0, m0, burnout)
    return total


def _potential_rise(problem, h):
    """U(h) - U(0) per unit mass (J/kg) of the problem's gravity."""
    e = problem.earth
    if not problem._orbital and problem.flat_gravity == "constant":
        return _gravity(problem, 0.0) * h
    return e.mu / e.radius - e.mu / (e.radius + h)


def _target_energy(problem):
    """``(phi_f lower bound (J/kg), the target fields as text)``, or None if the target
    sets neither speed nor altitude nor orbit."""
    tg, e = problem.target, problem.earth
    if tg.semi_major_axis is not None:
        return -e.mu / (2.0 * tg.semi_major_axis) + e.mu / e.radius, (
            f"target.semi_major_axis = {tg.semi_major_axis:g} m")
    if tg.perigee_altitude is not None:
        a = e.radius + 0.5 * (tg.perigee_altitude + tg.apogee_altitude)
        return -e.mu / (2.0 * a) + e.mu / e.radius, (
            f"target.perigee_altitude = {tg.perigee_altitude:g} m, apogee_altitude = "
            f"{tg.apogee_altitude:g} m")
    speed, what = _lower(tg.speed), []
    if speed:
        what.append(f"target.speed = {_text(tg.speed)} m/s")
    if not problem._orbital:
        vx, vy = (_least_abs(v) for v in (tg.vx, tg.vy))
        if math.hypot(vx, vy) > (speed or 0.0):
            speed = math.hypot(vx, vy)
            what.append(f"target.vx, vy = {_text(tg.vx)}, {_text(tg.vy)} m/s")
    h = _lower(tg.altitude)
    if h:
        what.append(f"target.altitude = {_text(tg.altitude)} m")
    if not speed and not h:
        return None
    return 0.5 * (speed or 0.0) ** 2 + _potential_rise(problem, h or 0.0), " with ".join(what)


def _text(value):
    """A target quantity as problem files write it: ``200000`` or ``[7000, 7100]``."""
    if value is None:
        return "free"
    if isinstance(value, tuple):
        return f"[{value[0]:g}, {value[1]:g}]"
    return f"{value:g}"


def _least_abs(value):
    """The least |v| of a target component (a number or (lower, upper)), 0 if free."""
    if value is None:
        return 0.0
    lo, hi = value if isinstance(value, tuple) else (value, value)
    return 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))


def _start_energy(problem):
    """phi_0 (J/kg) of the start: the pad's inertial speed on the round Earth."""
    if problem._orbital:
        from .earth import pad_state

        r, v = pad_state(problem.site, problem.earth)
        v0, h0 = float(np.linalg.norm(v)), float(np.linalg.norm(r)) - problem.earth.radius
    else:
        v0, h0 = problem.initial.speed, problem.initial.altitude
    return 0.5 * v0**2 + _potential_rise(problem, max(h0, 0.0))


def _check_delta_v(problem):
    """The least delta-v of the target against the ideal delta-v of the vehicle."""
    target = _target_energy(problem)
    if target is None:
        return
    phi_f, what = target
    least = math.sqrt(2.0 * max(phi_f, 0.0)) - math.sqrt(2.0 * _start_energy(problem))
    ideal = ideal_delta_v(problem)
    if least > ideal * (1.0 + DELTA_V_MARGIN):
        raise ProblemError(
            f"{what}: needs a delta-v of at least {least:.5g} m/s from the start "
            f"(energy bound, losses left out), above the vehicle's ideal delta-v {ideal:.5g} "
            "m/s (sum of Isp_vac g0 ln(m0 / mf) over the stages); no flight reaches it: lower "
            "the target, or add propellant or Isp")
