"""The phase sequence of an ascent NLP: vertical rise, burns per stage, coasts."""

from dataclasses import dataclass

from .models.binding import model_for
from .problem import Problem
from .validation import ProblemError


@dataclass(frozen=True)
class PhasePlan:
    """One phase of the NLP (internal, but printed in solutions)."""

    name: str
    stage: int
    vertical: bool = False  # flight-path angle held at 90 deg
    steer: bool = False  # thrust angle is a decision variable
    throttle: tuple = (1.0, 1.0)
    coast: bool = False
    duration: float | None = None  # fixed duration (s), else free
    end_mass: float | None = None  # fixed end mass (propellant depleted)
    min_mass: float = 0.0
    ends_at_pitchover: bool = False
    kick_after: bool = False
    drop_after: float = 0.0  # mass dropped after the phase (kg)
    ends_at: tuple = ()  # ("speed", m/s) or ("altitude", m): where the phase ends
    law: str = ""  # a parametric steering law of the phase ("linear_tangent")


def plan_phases(problem: Problem, steering: str | None = None) -> tuple:
    """The phase sequence of ``problem`` for a steering mode (default: the problem's).

    A stage that cannot throttle burns for its fixed burn time (unless it is the
    last one, which may stop early on the target); one that can throttle ends
    when its propellant is gone.
    """
    steering = steering or problem.steering
    veh = problem.vehicle
    ini = problem.initial
    model = model_for(problem)
    if steering == "linear_tangent" and not model.linear_tangent:
        raise ProblemError(
            f"steering = 'linear_tangent' needs model = 'cartesian' (the thrust angle from "
            f"the horizontal is its control); this problem has model = {problem.model!r}")
    if not model.gravity_turn and steering not in ("free", "linear_tangent"):
        raise ProblemError(
            f"steering = {steering!r}: on the {problem.model!r} model the optimizer chooses "
            "the thrust direction at every node (gravity turns are the 'flat' model's); use "
            "steering = 'free'")
    vertical_start = model.gravity_turn and ini.flight_path_angle >= 90.0 - 1e-9
    phases = []
    steered = steering in ("free", "linear_tangent")
    if steered and ini.tower is not None:
        stage = veh.stages[0]
        phases.append(PhasePlan("tower_clearance", 0, vertical=True, throttle=_throttle(stage),
                                min_mass=veh.burnout_mass(0),
                                ends_at=ini.tower))
    elif steered and model.singular_at_rest and ini.speed == 0:
        raise ProblemError(
            "initial.speed = 0 m/s with free steering: the 'flat' model divides by the speed "
            "(gamma' = ... / V), so a start from rest needs a vertical rise: set "
            "initial.tower_speed or initial.tower_height, or use model = 'cartesian'")
    if steering == "gravity_turn" and vertical_start:
        phases.append(PhasePlan("vertical_rise", 0, vertical=True,
                                throttle=_throttle(veh.stages[0]),
                                min_mass=veh.burnout_mass(0),
                                ends_at_pitchover=True, kick_after=steering == "gravity_turn"))
    for k, stage in enumerate(veh.stages):
        last = k == len(veh.stages) - 1
        burnout_mass = veh.burnout_mass(k)
        fixed = stage.min_throttle >= 1.0 and not last and not (phases and k == 0)
        name = {"vertical": "vertical", "gravity_turn": "gravity_turn", "free": "burn",
                "linear_tangent": "linear_tangent"}[steering]
        phases.append(PhasePlan(
            f"{name}_{stage.name}", k, vertical=steering == "vertical",
            steer=steering == "free", throttle=_throttle(stage),
            duration=stage.burn_time(problem.earth.g0) if fixed else None,
            end_mass=None if last or fixed else burnout_mass, min_mass=burnout_mass,
            drop_after=veh.dropped_after(k),
            law="linear_tangent" if steering == "linear_tangent" else ""))
        if not last and stage.coast_after > 0:
            phases.append(PhasePlan(f"coast_{stage.name}", k + 1, vertical=steering == "vertical",
                                    steer=model.steers_in_coast,
                                    throttle=(0.0, 0.0), coast=True, duration=stage.coast_after,
                                    min_mass=0.0))
    return tuple(phases)


def _throttle(stage):
    return (stage.min_throttle, 1.0)
