"""Smooth (C-infinity), finite building blocks for models the NLP sees.

Every function accepts floats, numpy arrays or CasADi symbols (SX/MX/DM) and
never branches on its input, so the same expression serves the simulator and
the optimizer.
"""

import casadi as ca
import numpy as np


def smooth_abs(x, eps):
    """``sqrt(x^2 + eps^2)``: C-infinity ``|x|``, equal to ``eps`` at 0 (eps > 0)."""
    return ca.sqrt(x * x + eps * eps)


def smooth_max(a, b, width):
    """C-infinity ``max(a, b)`` with a blend of about ``width`` (same units as a, b)."""
    return 0.5 * (a + b + smooth_abs(a - b, width))


def smooth_min(a, b, width):
    """C-infinity ``min(a, b)`` with a blend of about ``width``."""
    return 0.5 * (a + b - smooth_abs(a - b, width))


def smooth_clip(x, lo, hi, width):
    """C-infinity clamp of x into about [lo, hi]; exact (to ~width^2) well inside."""
    return smooth_min(smooth_max(x, lo, width), hi, width)


def safe_norm(v, eps):
    """Euclidean norm ``sqrt(v.v + eps^2)`` of a CasADi/numpy vector, finite and smooth at 0."""
    return ca.sqrt(ca.sumsqr(v) + eps * eps)


def inv_speed(speed, eps):
    """Regularized ``1/V``: ``V / (V^2 + eps^2)``; equals 1/V to rel. (eps/V)^2, 0 at V = 0."""
    return speed / (speed * speed + eps * eps)


def hinge(x, width):
    """Smooth ``max(0, x)``: ``(x + sqrt(x^2 + width^2)) / 2``, floats, numpy or CasADi."""
    root = ca.sqrt if isinstance(x, (ca.SX, ca.MX, ca.DM)) else np.sqrt
    return 0.5 * (x + root(x * x + width * width))


def rounded_table(xs, ys, max_width):
    """``f(x)`` through the points (xs, ys): linear between them with every corner rounded by
    :func:`hinge` (width a tenth of the narrowest spacing, at most ``max_width``), held at
    the end values beyond them. C-infinity, finite for any x, shape preserving: a rounded
    corner stays between its two lines, so f never leaves [min ys, max ys]."""
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    if len(xs) == 1:
        return lambda x: float(ys[0]) + 0 * x
    slopes = np.concatenate([[0.0], np.diff(ys) / np.diff(xs), [0.0]])
    kinks = np.diff(slopes)  # slope change at each point
    width = min(0.1 * float(np.min(np.diff(xs))), max_width)

    def f(x):
        return float(ys[0]) + sum(float(k) * hinge(x - float(x0), width)
                                  for k, x0 in zip(kinks, xs, strict=True))

    return f
