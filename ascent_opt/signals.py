"""Names, units and labels of every state, control, parameter and output."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Signal:
    """A named quantity: ``name`` used in code, ``unit`` (SI), ``label`` for plots."""

    name: str
    unit: str
    label: str


def table(*rows):
    """Tuple of Signals from ``(name, unit, label)`` rows."""
    return tuple(Signal(*r) for r in rows)


def names(signals):
    """The names of a tuple of Signals, in order."""
    return tuple(s.name for s in signals)
