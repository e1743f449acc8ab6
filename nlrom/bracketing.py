"""Root bracketing shared by the event-locating integrators (NL-ROM impacts, lumped backlash edges)."""

from __future__ import annotations

from nlrom.engine import kernel


@kernel
def illinois_step(x, g, lo, g_lo, hi, g_hi, side):
    """One Illinois update of a bracket [lo, hi] with g(lo) g(hi) < 0 by the trial point x,
    g = g(x) (modified regula falsi, Dowell & Jarratt 1971): x replaces the end whose sign it
    shares; when the same end is replaced twice running, the other end's value is halved so the
    next secant point moves past the stagnant end. ``side`` is +1 / -1 for the end replaced last
    (0 at the start). Returns (lo, g_lo, hi, g_hi, side)."""
    if (g > 0.0) == (g_hi > 0.0) and g != 0.0:
        hi, g_hi = x, g
        if side == 1:
            g_lo *= 0.5
        side = 1
    else:
        lo, g_lo = x, g
        if side == -1:
            g_hi *= 0.5
        side = -1
    return lo, g_lo, hi, g_hi, side
