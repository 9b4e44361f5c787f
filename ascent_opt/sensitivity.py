"""Sensitivities at an optimum: the derivative of the optimal objective with respect to the
problem's inputs, named by their problem-file paths (``vehicle.stages[0].isp_vac``,
``limits.max_dynamic_pressure``), from one solution (no re-solve:
:func:`ascent_opt.nlp.sensitivity.objective_rate`).

What a designer asks first: kg of final mass per second of Isp, per kg of dry mass, per
kPa of q_max. The derivatives are first order at the optimum (the active set held); they
are checked against central differences of re-solves in the tests. They are exact for the
NLP solved, whose mesh they inherit: :func:`sensitivity_errors` estimates each one's
discretization error as its change on the mesh twice as fine that the verdict solved
(``Solution.finer``).
"""

import math
import numbers

from .nlp.sensitivity import SensitivityError, objective_rate
from .pathlimits import active
from .study import get_path, set_path
from .validation import ProblemError

#: Stage inputs differentiated by default (each stage), when numeric.
STAGE_INPUTS = ("thrust_vac", "isp_vac", "propellant_mass", "dry_mass", "reference_area",
                "drag_coefficient")


def default_inputs(problem):
    """The inputs :func:`sensitivities` differentiates by default: each stage's thrust,
    Isp, propellant and dry mass, reference area and constant drag coefficient, the
    payload mass, and every path limit in force."""
    paths = []
    for k, stage in enumerate(problem.vehicle.stages):
        for name in STAGE_INPUTS:
            value = getattr(stage, name)
            if isinstance(value, numbers.Real) and value > 0:
                paths.append(f"vehicle.stages[{k}].{name}")
    paths.append("vehicle.payload_mass")
    paths += [f"limits.{pl.field}" for pl in active(problem.limits)]
    return paths


def sensitivities(solution, inputs: list[str] | None = None,
                  relative_step: float = 1e-6) -> dict[str, float]:
    """``{path: d objective / d input}`` at ``solution`` (objective unit per SI unit of the
    input as problem files give it: m/s per Pa, kg per s of Isp), for ``inputs`` (default
    :func:`default_inputs`); NaN for an input whose change alters the NLP's structure.

    The step is ``relative_step`` of the input (of 1 where it is 0); where the input
    cannot move down (a zero payload), the difference is one-sided."""
    problem = solution.problem
    if not solution.converged:
        raise SensitivityError(f"the solve did not converge ({solution.status}): no "
                               "sensitivities")
    out = {}
    for path in default_inputs(problem) if inputs is None else inputs:
        value = get_path(problem, path)
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ProblemError(f"{path} = {value!r}: not a number, it has no derivative")
        step = relative_step * (abs(value) or 1.0)
        try:
            set_path(problem, path, value - step)
            centre = 0.0
        except ProblemError:  # at a bound: difference forward
            centre = step

        def moved(h, path=path, value=value, centre=centre):
            return set_path(problem, path, value + centre + h)

        try:
            out[path] = objective_rate(solution, moved, step)
        except SensitivityError:
            out[path] = math.nan
    return out


def sensitivity_errors(solution, rates, relative_step: float = 1e-6) -> dict[str, float]:
    """``{path: discretization error estimate}`` of the sensitivities ``rates`` (as
    :func:`sensitivities` gives them, same unit): ``|rate on the finer mesh - rate|``,
    the finer mesh the one on which the verdict estimated the objective's discretization
    error (``solution.finer``: every interval split in two). NaN where there is no finer
    solve (a solve not verified far enough to make one) or no rate."""
    finer = getattr(solution, "finer", None)
    if finer is None or not finer.converged:
        return dict.fromkeys(rates, math.nan)
    fine = sensitivities(finer, list(rates), relative_step)
    return {path: abs(fine[path] - rate) for path, rate in rates.items()}
