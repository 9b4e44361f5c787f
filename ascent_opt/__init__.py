"""ascent_opt: launch-vehicle ascent trajectories from one CasADi model.

The equations of motion are written once (:mod:`ascent_opt.dynamics`); the
simulator (:func:`simulate`) and the direct-collocation optimizer
(:func:`solve`, IPOPT) both call them.
"""

from .atmosphere import Atmosphere
from .earth import Earth, LaunchSite, launch_site_velocity
from .optimize import Solution, SolveError, solve
from .problem import (
    Guidance,
    InitialState,
    Limits,
    Problem,
    Target,
    bundled_problems,
    load_problem,
)
from .simulate import simulate
from .transcription import HermiteSimpson, Radau, Trapezoidal
from .validation import ProblemError
from .vehicle import Stage, Vehicle

__all__ = [
    "Atmosphere", "Earth", "LaunchSite", "launch_site_velocity", "Solution", "SolveError",
    "solve", "Guidance", "InitialState", "Limits", "Problem", "Target", "bundled_problems",
    "load_problem", "simulate", "HermiteSimpson", "Radau", "Trapezoidal", "ProblemError",
    "Stage", "Vehicle",
]
