"""Brent's root-finding step, compiled with numba, shared by the closed form's root finder
(:func:`dynamics._closed_form.brent_root`) and the vibration method's
(:func:`dynamics.stability._brent`), which differ only in the function they evaluate.

Brent, *Algorithms for minimization without derivatives* (1973), ch. 4 (``zero``).
"""

from __future__ import annotations

import numba

__all__ = ["brent_step"]

_EPS = 2.2e-16


@numba.njit(cache=True)
def brent_step(a, b, c, fa, fb, fc, d, e, rtol, atol):
    """One iteration of Brent's method on the bracket of ``b`` (``f(b) = fb``) and ``c``,
    with ``a`` the previous iterate. Tolerance ``2 eps |b| + (rtol |b| + atol) / 2``.

    Returns ``(a, b, c, fa, fb, fc, d, e, done)``: with ``done`` the root is ``b``;
    otherwise the caller evaluates ``fb = f(b)`` at the new ``b`` and calls again.
    """
    if (fb > 0.0) == (fc > 0.0):
        c = a
        fc = fa
        d = b - a
        e = d
    if abs(fc) < abs(fb):
        a, b, c = b, c, b
        fa, fb, fc = fb, fc, fb
    tol = 2.0 * _EPS * abs(b) + 0.5 * (rtol * abs(b) + atol)
    m = 0.5 * (c - b)
    if abs(m) <= tol or fb == 0.0:
        return a, b, c, fa, fb, fc, d, e, True
    if abs(e) >= tol and abs(fa) > abs(fb):
        s = fb / fa
        if a == c:
            pp = 2.0 * m * s
            qq = 1.0 - s
        else:
            qa = fa / fc
            r = fb / fc
            pp = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0))
            qq = (qa - 1.0) * (r - 1.0) * (s - 1.0)
        if pp > 0.0:
            qq = -qq
        else:
            pp = -pp
        if 2.0 * pp < min(3.0 * m * qq - abs(tol * qq), abs(e * qq)):
            e = d
            d = pp / qq
        else:
            d = m
            e = m
    else:
        d = m
        e = m
    a = b
    fa = fb
    if abs(d) > tol:
        b += d
    else:
        b += tol if m > 0.0 else -tol
    return a, b, c, fa, fb, fc, d, e, False
