"""Velocity-loss accounting: where every m/s of the rocket's ideal delta-V went.

Speed budget (each term an integral over the flight of a loss rate output by the
model Functions in :mod:`ascent_opt.models.dynamics`)::

    final_speed - initial_speed = ideal - gravity - drag - steering   (+ rotation)

ideal = int T/m dt (rocket equation: Isp g0 ln(m0/mf) in vacuum), gravity =
int g sin(gamma) dt, drag = int D/m dt, steering = int T/m (1 - cos alpha) dt.
On the round Earth the speeds are inertial and ``rotation`` is the inertial
speed the pad already has, Omega (R + h) cos L; the speed change is counted from
rest on the pad.
"""

from dataclasses import asdict, dataclass

#: Budget terms in order (m/s; rotation only on the round Earth, else 0).
LOSS_TERMS = ("ideal", "gravity", "drag", "steering", "rotation")
#: The cumulative series of the integrated terms in a Trajectory (m/s).
LOSS_SERIES = ("ideal_dv", "gravity_loss", "drag_loss", "steering_loss")


@dataclass(frozen=True)
class LossBudget:
    """A closed speed budget, m/s."""

    ideal: float
    gravity: float
    drag: float
    steering: float
    rotation: float
    achieved: float  # final speed minus initial Earth-relative speed

    @property
    def total_loss(self):
        """gravity + drag + steering (m/s)."""
        return self.gravity + self.drag + self.steering

    @property
    def closure_error(self):
        """(ideal - losses + rotation) - achieved, m/s: 0 up to integration error."""
        return self.ideal - self.total_loss + self.rotation - self.achieved

    def as_dict(self):
        """Plain dict with every term and the total loss (m/s)."""
        d = asdict(self)
        d["total_loss"] = self.total_loss
        return d

    def to_pandas(self):
        """The terms and the total loss as a pandas Series, m/s (needs pandas)."""
        import pandas as pd

        return pd.Series(self.as_dict(), name="m/s")

    def __repr__(self):
        """One line: the closed budget, m/s."""
        return (f"<LossBudget m/s: ideal {self.ideal:.5g} - gravity {self.gravity:.5g} "
                f"- drag {self.drag:.5g} - steering {self.steering:.5g} "
                f"+ rotation {self.rotation:.5g} = achieved {self.achieved:.5g} "
                f"(total loss {self.total_loss:.5g}, closure {self.closure_error:.2g})>")

    def _repr_html_(self):
        """The budget as a small HTML table, m/s (Jupyter)."""
        rows = [("ideal delta-V", "", self.ideal), ("gravity loss", "-", self.gravity),
                ("drag loss", "-", self.drag), ("steering loss", "-", self.steering),
                ("Earth rotation", "+", self.rotation), ("achieved", "=", self.achieved),
                ("total loss", "", self.total_loss), ("closure error", "", self.closure_error)]
        body = "".join(f"<tr><th style='text-align:left'>{name}</th><td>{sign}</td>"
                       f"<td>{value:.5g}</td><td>m/s</td></tr>" for name, sign, value in rows)
        return f"<table><caption>Loss budget</caption>{body}</table>"
