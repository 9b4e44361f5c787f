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

import sys as _sys
import types as _types

#: Where each public name is defined: they are imported on first use (PEP 562), so
#: ``import ascent_opt.cli`` loads no CasADi and the command line can take Ctrl-C at once.
_PUBLIC = {
    ".airframe": ("Airframe",),
    ".compare": ("Comparison", "compare"),
    ".earth": ("Body", "Earth", "LaunchSite", "launch_site_velocity"),
    ".loads": ("LoadsReport", "wind_loads"),
    ".models.atmosphere": ("Atmosphere",),
    ".models.dynamics": ("register_model",),
    ".models.usermodel": ("define_model",),
    ".models.winds": ("DesignWind", "MeasuredWind", "design_cases", "load_wind_cases"),
    ".nlp.optimize": ("Solution", "SolveError", "solve"),
    ".nlp.transcription": ("HermiteSimpson", "Radau", "Trapezoidal"),
    ".problem": ("Guidance", "InitialState", "Limits", "Problem", "Target",
                 "bundled_problems", "load_problem"),
    ".results": ("LoadedResult", "load_result", "save_result"),
    ".simulation.simulate": ("simulate",),
    ".validation": ("ProblemError",),
    ".vehicle": ("Stage", "Vehicle"),
}
_WHERE = {name: module for module, names in _PUBLIC.items() for name in names}


def _version():
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ascent-opt")  # the installed distribution's version
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "0+unknown"


def __getattr__(name):
    """A public name, imported from its module on first use."""
    if name == "__version__":
        value = _version()
    elif name in _WHERE:
        from importlib import import_module

        value = getattr(import_module(_WHERE[name], __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted({*globals(), *__all__})


class _Package(_types.ModuleType):
    """The package module: importing the submodule ``ascent_opt.compare`` binds it as an
    attribute of the package, which would hide the function ``compare``; the function
    keeps the name (as when every name was imported at once)."""

    def __setattr__(self, name, value):
        if isinstance(value, _types.ModuleType) and name in _WHERE:
            return
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package

__all__ = [
    "__version__",
    "Atmosphere", "Body", "Earth", "LaunchSite", "launch_site_velocity", "Solution", "SolveError",
    "solve", "Guidance", "InitialState", "Limits", "Problem", "Target", "bundled_problems",
    "load_problem", "simulate", "HermiteSimpson", "Radau", "Trapezoidal", "ProblemError",
    "Stage", "Vehicle", "Comparison", "compare", "LoadedResult", "load_result", "save_result",
    "define_model", "register_model", "Airframe", "DesignWind", "MeasuredWind", "design_cases",
    "load_wind_cases", "LoadsReport", "wind_loads",
]
