"""The verdict on a solve: is the optimum real? Checked against its independent re-flight.

A solution is

* ``verified``: IPOPT converged and the CVODES re-flight of its controls, from the
  initial state, meets every path limit between nodes, every target and the objective
  within the problem's :class:`~ascent_opt.problem.Verification` tolerances, and no stage
  burns propellant it does not have (its mass stays above its burn-out mass), and the
  objective's discretization error estimate, its change on a mesh twice as fine
  (:func:`ascent_opt.nlp.refine.with_discretization_estimate`), is within the objective
  tolerance;
* ``inaccurate``: IPOPT converged on the mesh, but the re-flight misses or the
  discretization estimate is above tolerance; each miss is named (``"re-flown q exceeds
  max_dynamic_pressure by 12.8 % at t = 81.0 s"``);
* ``failed``: IPOPT did not converge (its status and the most violated constraints);
* ``unverified``: IPOPT converged and no re-flight was asked for (``resimulate=False``).

Only ``verified`` is a success. Tolerances, by default: 1 % over any path limit; 0.1 %
of any target and of the objective (of a reference magnitude, 1 % of the Earth radius
or circular speed, where the value itself is near zero; absolute for eccentricity);
0.1 deg on angles.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..models.binding import model_for
from ..pathlimits import active
from ..problem import parse_objective

OUTCOMES = ("verified", "inaccurate", "failed", "unverified")


@dataclass(frozen=True)
class Check:
    """One comparison of the re-flight with the problem.

    ``miss`` and ``allowed`` are in ``unit`` (``%`` for path limits, relative ones);
    ``method`` says how a miss that is an estimate was estimated ("" for the others).
    """

    name: str
    miss: float
    allowed: float
    unit: str
    ok: bool
    text: str  # the miss in words
    method: str = ""

    def as_dict(self):
        return {"name": self.name, "miss": self.miss, "allowed": self.allowed,
                "unit": self.unit, "ok": self.ok, "text": self.text, "method": self.method}


@dataclass(frozen=True)
class Verdict:
    """The outcome of a solve and the reasons: named misses or IPOPT's diagnosis."""

    outcome: str
    reasons: tuple = ()
    checks: tuple = ()

    @property
    def success(self):
        return self.outcome == "verified"

    def text(self):
        """One line: the outcome, then the reasons (``;``-separated)."""
        if self.outcome == "verified":
            return ("verified: the re-flight meets every path limit and target, and the "
                    f"objective's discretization error is within tolerance ({len(self.checks)} "
                    "checks)")
        return f"{self.outcome}: " + "; ".join(self.reasons) if self.reasons else self.outcome

    def worst(self):
        """Largest miss over its allowance among the checks (below 1: all within)."""
        return max((c.miss / c.allowed for c in self.checks if c.allowed > 0), default=0.0)

    def as_dict(self):
        return {"outcome": self.outcome, "reasons": list(self.reasons),
                "checks": [c.as_dict() for c in self.checks]}


def failed(status, diagnosis=()):
    """The verdict of a solve IPOPT did not converge."""
    found = tuple(diagnosis) or ("no constraint is violated at the last iterate: it is "
                                 "feasible but not yet optimal",)
    return Verdict("failed", (f"IPOPT {status}",) + found)


def verify(solution, flight) -> Verdict:
    """Compare the re-flown ``flight`` (a Trajectory) with ``solution``'s problem."""
    problem = solution.problem
    tol = problem.verification
    checks = list(path_limit_checks(problem, flight, tol.path_limit))
    checks += target_checks(problem, flight, tol)
    checks += objective_checks(solution, flight, tol.target)
    checks += user_target_checks(solution, flight, tol.target)
    checks += ground_checks(problem, flight, tol.target)
    checks += propellant_checks(solution, flight)
    if not getattr(flight, "success", True):
        checks.append(Check("re-flight", 1.0, 0.0, "", False,
                            f"the re-flight ended early: {flight.message}"))
    reasons = tuple(c.text for c in checks if not c.ok)
    return Verdict("inaccurate" if reasons else "verified", reasons, tuple(checks))


# ---------------------------------------------------------------- the checks


def path_limit_checks(problem, flight, allowed):
    """Every path limit in force against the whole re-flight (between nodes too)."""
    out = []
    for pl in active(problem.limits):
        excess = pl.excess(flight, problem.limits)
        k = int(np.argmax(excess))
        worst = max(float(excess[k]), 0.0)
        out.append(Check(pl.field, 100 * worst, 100 * allowed, "%", worst <= allowed,
                         f"re-flown {pl.label} by {100 * worst:.2f} % at t = "
                         f"{flight.time[k]:.1f} s ({100 * allowed:g} % allowed)"))
    return out


def final_quantities(problem, x):
    """Target quantities of a final state ``x`` (SI, angles in deg): the model's
    :meth:`final_quantities` (altitude, speed, flight-path angle; the orbit on the round
    Earth)."""
    return model_for(problem).final_quantities(x)


#: Targets on the whole flight: unit and the floor of their tolerance (s; fraction of the
#: lift-off mass).
OTHER_UNITS = {"final_time": ("s", 1.0), "final_mass": ("kg", 1e-2)}
#: Target fields by kind: angles (deg, absolute), eccentricity (absolute), lengths, speeds.
ANGLES = ("flight_path_angle", "inclination", "raan", "argument_of_perigee")
LENGTHS = ("altitude", "perigee_altitude", "apogee_altitude", "semi_major_axis")


def target_checks(problem, flight, tol):
    """Every target set in ``problem.target`` against the re-flight's final state."""
    tg = problem.target
    x = _final_state(problem, flight)
    have = final_quantities(problem, x)
    have.update(final_time=float(flight.time[-1]), final_mass=float(flight["m"][-1]))
    R = problem.earth.radius
    vc = math.sqrt(problem.earth.mu / R)
    out = []
    for name, value in have.items():
        want = getattr(tg, name, None)
        if want is None:
            continue
        lo, hi = (want, want) if np.isscalar(want) else want
        if name in ("raan", "argument_of_perigee"):  # on the circle
            miss = abs((value - lo + 180.0) % 360.0 - 180.0)
        else:
            miss = max(lo - value, value - hi, 0.0)
        if name in ANGLES:
            allowed, unit, shown = tol.angle, "deg", f"{miss:.3g} deg"
        elif name == "eccentricity":
            allowed, unit, shown = tol.target, "", f"{miss:.3g}"
        elif name in OTHER_UNITS:
            unit, floor = OTHER_UNITS[name]
            floor = floor if name == "final_time" else floor * problem.vehicle.liftoff_mass
            allowed = tol.target * max(abs(lo), abs(hi), floor)
            shown = f"{miss:.3g} {unit}"
        else:
            floor = 1e-2 * (R if name in LENGTHS else vc)
            allowed = tol.target * max(abs(lo), abs(hi), floor)
            unit = "m" if name in LENGTHS else "m/s"
            shown = _length(miss) if name in LENGTHS else f"{miss:.3g} m/s"
        out.append(Check(f"target.{name}", miss, allowed, unit, miss <= allowed,
                         f"re-flown final {name.replace('_', ' ')} misses target.{name} "
                         f"by {shown} (re-flown {_value(name, value)})"))
    return out


def objective_checks(solution, flight, rel):
    """The objective re-flown against its collocated value (relative ``rel``)."""
    value = reflown_objective(solution, flight)
    if value is None:
        return []
    problem = solution.problem
    J = float(solution.objective)
    floor = _objective_floor(problem, solution)
    miss = abs(value - J) / max(abs(J), floor)
    return [Check("objective", 100 * miss, 100 * rel, "%", miss <= rel,
                  f"re-flown objective {value:.6g} differs from the collocated {J:.6g} by "
                  f"{100 * miss:.3g} % ({100 * rel:g} % allowed)")]


#: The name of the check on the objective's discretization error.
DISCRETIZATION = "objective discretization"
#: How it is estimated.
FINER_MESH = "finer mesh: every interval split in two, solved from this solution"


def discretization_check(solution, finer, rel):
    """The objective's discretization error, estimated as its change on a mesh twice as
    fine (``finer``, solved from ``solution``), against ``rel`` relative (the objective
    check's floor where the objective is near zero). A re-flight agrees with the NLP it
    flies, however coarse its mesh: only a finer mesh says how far the NLP's optimum is
    from the problem's. Not estimated (a miss) if the finer solve did not converge."""
    nodes = sum(len(m.state_tau) for m in finer.method)
    if not finer.converged:
        return Check(DISCRETIZATION, 1.0, 0.0, "", False,
                     f"the objective's discretization error is not estimated: the solve on "
                     f"a mesh twice as fine ({nodes} nodes) failed ({finer.status})",
                     FINER_MESH)
    J, fine = float(solution.objective), float(finer.objective)
    floor = _objective_floor(solution.problem, solution)
    miss = abs(fine - J) / max(abs(J), floor)
    return Check(DISCRETIZATION, 100 * miss, 100 * rel, "%", miss <= rel,
                 f"objective discretization error estimate {100 * miss:.3g} % "
                 f"({100 * rel:g} % allowed): the objective {J:.6g} is {fine:.6g} on a mesh "
                 f"twice as fine ({nodes} nodes)", FINER_MESH)


def with_discretization(verdict, check):
    """``verdict`` with the discretization ``check`` added (inaccurate if it misses)."""
    reasons = verdict.reasons + (() if check.ok else (check.text,))
    outcome = verdict.outcome if check.ok else "inaccurate"
    return Verdict(outcome, reasons, verdict.checks + (check,))


def estimated(verdict):
    """Whether ``verdict`` has its objective discretization check."""
    return verdict is not None and any(c.name == DISCRETIZATION for c in verdict.checks)


def reflown_finals(solution, flight):
    """The final quantities of the re-flight by name, numbers: every state and output at
    its end, ``final_time`` and the loss integrals (what objective and target callables
    receive as expressions in the NLP)."""
    finals = {name: float(flight[name][-1]) for name in flight.series}
    lo = flight.losses
    finals.update(final_time=float(flight.time[-1]), total_loss=lo.total_loss, ideal=lo.ideal,
                  gravity_loss=lo.gravity, drag_loss=lo.drag, steering_loss=lo.steering)
    return finals


def user_target_checks(solution, flight, rel):
    """The ``targets`` callable of the solve, evaluated on the re-flight's end."""
    fn = getattr(solution, "targets_function", None)
    if fn is None:
        return []
    from .assembly import check_targets

    out = []
    for name, (expr, lo, hi) in check_targets(fn(reflown_finals(solution, flight))).items():
        value = float(expr)
        miss = max(lo - value, value - hi, 0.0)
        bounds = [abs(b) for b in (lo, hi) if math.isfinite(b)]
        allowed = rel * max(bounds + [1.0])
        out.append(Check(f"targets.{name}", miss, allowed, "", miss <= allowed,
                         f"re-flown {name} misses its target by {miss:.3g} (re-flown "
                         f"{value:.6g}, target [{lo:g}, {hi:g}])"))
    return out


def reflown_objective(solution, flight):
    """The objective quantity of the re-flight (None if it cannot be evaluated)."""
    problem = solution.problem
    x = _final_state(problem, flight)
    q = final_quantities(problem, x)
    fn = getattr(solution, "objective_function", None)
    if fn is not None:
        try:
            return float(fn(reflown_finals(solution, flight)))
        except Exception:  # an expression that needs symbols: not checked
            return None
    _, qty = parse_objective(problem.objective)
    return {"final_mass": float(flight["m"][-1]), "final_speed": q["speed"],
            "final_altitude": q["altitude"], "final_time": float(flight.time[-1]),
            "total_loss": flight.losses.total_loss}[qty]


def ground_checks(problem, flight, rel):
    """The re-flight stays above the ground after lift-off."""
    h = np.asarray(flight["altitude"])
    floor = min(float(h[0]), 0.0) - rel * 1e-2 * problem.earth.radius
    k = int(np.argmin(h))
    ok = bool(h[k] >= floor)
    return [Check("ground", max(floor - float(h[k]), 0.0), 0.0, "m", ok,
                  f"the re-flight is below the ground by {_length(-float(h[k]))} at t = "
                  f"{flight.time[k]:.1f} s")] if not ok else []


#: A phase's mass may fall below its floor by this fraction of the stage's mass at ignition
#: (the NLP's bound tolerance, CVODES rounding) and still hold; any more is propellant
#: that is not there.
MASS_FLOOR = 1e-6


def propellant_checks(solution, flight):
    """No stage burns propellant it does not have: in each phase, the re-flown mass and
    the collocated one stay above the burn-out mass of the phase's stage (its dry mass and
    everything it carries: the stages above, payload, fairing), within MASS_FLOOR of the
    stage's mass at ignition. One check: the largest deficit relative to its allowance,
    in kg, with where and when."""
    veh = solution.problem.vehicle
    worst = None
    for i, (ph, res) in enumerate(zip(solution.plan, solution.phases, strict=True)):
        stage = veh.stages[ph.stage]
        floor = veh.burnout_mass(ph.stage)
        allowed = MASS_FLOOR * veh.mass_at_ignition(ph.stage)
        mask = np.asarray(flight.phase) == i
        for source, t, m in (("re-flown", np.asarray(flight.time)[mask],
                              np.asarray(flight["m"])[mask]),
                             ("collocated", np.asarray(res.time),
                              np.asarray(res.states["m"]))):
            if m.size == 0:
                continue
            k = int(np.argmin(m))
            deficit = float(floor - m[k])
            found = (deficit / allowed, deficit, allowed, source, float(t[k]), float(m[k]),
                     floor, stage.name)
            if worst is None or found[0] > worst[0]:
                worst = found
    if worst is None:
        return []
    _, deficit, allowed, source, t, m, floor, name = worst
    ok = deficit <= allowed
    if not ok:
        text = (f"the {source} mass falls {deficit:.3g} kg below the burn-out mass of "
                f"{name} ({floor:.6g} kg) at t = {t:.1f} s: it burns propellant the stage "
                f"does not have ({allowed:.2g} kg allowed)")
    else:
        text = (f"the mass stays above each stage's burn-out mass: closest {-deficit:+.3g} kg "
                f"({source}, {name}, t = {t:.1f} s; {allowed:.2g} kg below allowed)")
    return [Check("propellant", max(deficit, 0.0), allowed, "kg", ok, text)]


def _final_state(problem, flight):
    model = model_for(problem)
    return np.array([float(flight[s.name][-1]) for s in model.states])


def _objective_floor(problem, solution):
    _, qty = parse_objective(problem.objective)
    R = problem.earth.radius
    vc = math.sqrt(problem.earth.mu / R)
    return {"final_mass": 1e-2 * problem.vehicle.liftoff_mass, "final_speed": 1e-2 * vc,
            "final_altitude": 1e-2 * R, "final_time": 1e-9,
            "total_loss": 1e-2 * vc}.get(qty, 1e-9)


def _length(metres):
    return f"{metres / 1e3:.3g} km" if abs(metres) >= 1e3 else f"{metres:.3g} m"


def _value(name, value):
    if name in OTHER_UNITS:
        return f"{value:.6g} {OTHER_UNITS[name][0]}"
    if name in ANGLES:
        return f"{value:.4g} deg"
    if name == "eccentricity":
        return f"{value:.4g}"
    return _length(value) if name in LENGTHS else f"{value:.6g} m/s"
