"""A flown trajectory's attitude program flown again, open loop, through another atmosphere
(design winds): what a vehicle steering by its pitch program meets in a wind it was not
designed for.

The program is the nominal's throttle and thrust attitude against time, phase by phase
(pitch theta = gamma + alpha on the flat polar model, theta on the Cartesian one, the
inertial thrust direction on the round Earth), with the nominal's phase durations, its
pitch-over kick and its staging drops. The wind then changes the air-relative velocity,
hence q, alpha, drag and the path, while the attitude stays as programmed.
"""

import math

import numpy as np

from ..models.binding import initial_state, model_for, pitch_over
from ..models.signals import names
from .reflight import reflight_outcome
from .simulate import N_GRID, Flight, trajectory_of
from .trajectory import Event, Trajectory

#: Flight-path angle (rad) within which a phase of the nominal counts as held vertical.
VERTICAL_TOL = 1e-9


#: Largest output spacing (s) of a flight through winds: a 300 m gust crossed at up to
#: 750 m/s spans four samples, so no gust falls between two (the loads' peaks are then
#: located between the samples, :func:`refly`).
OUTPUT_SPACING = 0.1


def fly_attitude_program(problem, nominal: Trajectory, atmosphere,
                         spacing: float = OUTPUT_SPACING) -> Trajectory:
    """Fly ``nominal``'s attitude program open loop with CVODES through ``atmosphere``.

    Parameters
    ----------
    problem : Problem
        The problem ``nominal`` was flown for.
    nominal : Trajectory
        A simulated flight or the re-flight of an optimum (it must carry ``phase_stages``).
    atmosphere : Atmosphere
        The atmosphere of the case, usually ``problem.atmosphere`` with design winds.
    spacing : float
        The largest output spacing (s): the flight is integrated in pieces of at most
        ``(N_GRID - 1) * spacing`` seconds, each output on N_GRID points.

    Returns
    -------
    Trajectory
        The flight of the case; unsuccessful (``ground impact ...``) if it goes through the
        ground. Phases the nominal held vertical (flight-path angle 90 deg throughout) are
        held vertical again.
    """
    if len(nominal.phase_stages) != len(nominal.phase_names):
        raise ValueError("the nominal trajectory does not say which stage flies each phase "
                         "(phase_stages); fly it with ascent_opt.simulate or solve")
    if not spacing > 0:
        raise ValueError(f"spacing = {spacing!r} s: give a positive output spacing")
    case = problem.replace(atmosphere=atmosphere)
    fl = Flight(case, 0.0, initial_state(case))
    phases = _phases(nominal)
    for i, idx in enumerate(phases):
        law = _phase_law(case, nominal, i, fl.t)
        if law is not None:
            name, stage, kind, w, duration, vertical, table = law
            fl.segment(name, stage, kind, w, duration, vertical, table=table,
                       horizon=(N_GRID - 1) * spacing)
        if i + 1 < len(phases):
            _boundary(case, fl, nominal, idx[-1], phases[i + 1][0])
    return trajectory_of(fl, *reflight_outcome(fl))


def refly(problem, nominal: Trajectory, flight: Trajectory, atmosphere, k: int,
          duration: float, start=None):
    """``flight`` (``nominal``'s attitude program flown through ``atmosphere`` by
    :func:`fly_attitude_program`) flown again from its sample ``k`` for ``duration`` s,
    within that sample's phase, on N_GRID output points: ``(time, series)`` (s; every
    state, control and model output by name, SI), the same model, law and integrator as
    the flight. ``start = (time, series, j)`` starts instead from sample ``j`` of an
    earlier re-flight ``(time, series)`` in the same phase."""
    case = problem.replace(atmosphere=atmosphere)
    j = int(flight.phase[k])  # the flight's phase: the nominal's with a duration
    i = [n for n, idx in enumerate(_phases(nominal))
         if nominal.time[idx[-1]] > nominal.time[idx[0]]][j]
    t_phase = float(flight.time[np.flatnonzero(flight.phase == j)[0]])
    name, stage, kind, w, _, vertical, table = _phase_law(case, nominal, i, t_phase)
    model = model_for(case, stage)
    t0, series, at = (float(flight.time[k]), flight.series, k) if start is None else start
    x = np.array([series[n][at] for n in names(model.states)], dtype=float)
    fl = Flight(case, t0, x)
    fl.segment(name, stage, kind, w, float(duration), vertical, table=table)
    return fl.chunks[0]


def _phases(nominal):
    """The sample indices of each of ``nominal``'s phases."""
    return [np.flatnonzero(nominal.phase == i) for i in range(len(nominal.phase_names))]


def _phase_law(case, nominal, i, t0):
    """The arguments of :meth:`Flight.segment` that fly phase ``i`` of ``nominal``'s
    attitude program from time ``t0`` (s): ``(name, stage, law, w, duration, vertical,
    table)``; None for a phase of no duration."""
    idx = _phases(nominal)[i]
    name, stage = nominal.phase_names[i], nominal.phase_stages[i]
    ts = nominal.time[idx]
    duration = float(ts[-1] - ts[0])
    if not duration > 0:
        return None
    model = model_for(case, stage)
    fpa = np.asarray(nominal["flight_path_angle"])[idx]
    vertical = bool(np.all(np.abs(fpa - math.pi / 2) < VERTICAL_TOL))
    U = np.vstack([np.asarray(nominal[n])[idx] for n in names(model.controls)])
    U = model.attitude_controls(U, {k: np.asarray(v)[idx] for k, v in nominal.series.items()})
    tau, keep = np.unique((ts - ts[0]) / duration, return_index=True)
    w = np.concatenate([[t0, duration], U[:, keep].ravel(order="F")])
    return name, stage, model.attitude_law, w, duration, vertical, tuple(tau)


def _boundary(case, fl, nominal, last, first):
    """The nominal's jumps between two phases: its kick, its mass drop, its events."""
    t = nominal.time[last]
    for e in nominal.events:
        if abs(e.time - t) <= 1e-9 * max(1.0, abs(t)):
            fl.events.append(Event(e.name, fl.t))
    fpa = np.asarray(nominal["flight_path_angle"])
    if (nominal.event_time("pitchover") is not None
            and abs(nominal.event_time("pitchover") - t) <= 1e-9 * max(1.0, abs(t))
            and abs(fpa[first] - fpa[last]) > VERTICAL_TOL):
        fl.x = pitch_over(case, fl.x, 90.0 - math.degrees(float(fpa[first])))
    m = np.asarray(nominal["m"])
    drop = float(m[last] - m[first])
    if drop > 0:
        fl.x[-1] -= drop

