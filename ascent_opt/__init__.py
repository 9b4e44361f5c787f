"""ascent_opt: launch-vehicle ascent trajectories from one CasADi model.

The equations of motion are written once (:mod:`ascent_opt.models.dynamics`); the
simulator (:func:`simulate`) and the direct-collocation optimizer
(:func:`solve`, IPOPT) both call them. :func:`compare` puts the free-steering
optimum beside the best gravity turn; :mod:`ascent_opt.plotting` draws flights
and solutions (imported on demand: ``from ascent_opt.plotting import dashboard``);
:func:`save_result` / :func:`load_result` write and read JSON and CSV;
:func:`define_model` makes a model of the user's own equations; :func:`wind_loads` flies a
trajectory's attitude program through design winds (:class:`DesignWind`) and judges its
loads, stability and thrust-vector budget from the stages' :class:`Airframe` data.
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

from .airframe import Airframe
from .compare import Comparison, compare
from .earth import Body, Earth, LaunchSite, launch_site_velocity
from .loads import LoadsReport, wind_loads
from .models.atmosphere import Atmosphere
from .models.dynamics import register_model
from .models.usermodel import define_model
from .models.winds import DesignWind, MeasuredWind, design_cases, load_wind_cases
from .nlp.optimize import Solution, SolveError, solve
from .nlp.transcription import HermiteSimpson, Radau, Trapezoidal
from .problem import (
    Guidance,
    InitialState,
    Limits,
    Problem,
    Target,
    bundled_problems,
    load_problem,
)
from .results import LoadedResult, load_result, save_result
from .simulation.simulate import simulate
from .validation import ProblemError
from .vehicle import Stage, Vehicle

try:
    __version__ = _version("ascent-opt")  # the installed distribution's version
except PackageNotFoundError:  # run from a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "__version__",
    "Atmosphere", "Body", "Earth", "LaunchSite", "launch_site_velocity", "Solution", "SolveError",
    "solve", "Guidance", "InitialState", "Limits", "Problem", "Target", "bundled_problems",
    "load_problem", "simulate", "HermiteSimpson", "Radau", "Trapezoidal", "ProblemError",
    "Stage", "Vehicle", "Comparison", "compare", "LoadedResult", "load_result", "save_result",
    "define_model", "register_model", "Airframe", "DesignWind", "MeasuredWind", "design_cases",
    "load_wind_cases", "LoadsReport", "wind_loads",
]
