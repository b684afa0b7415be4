"""Constants and formatting helpers shared by the benchmark modules (imports nothing heavy)."""

from __future__ import annotations

#: The sections of ``rodsleeve bench``, in the order they run.
SECTIONS = ("oracle", "model", "speed_error", "peers", "envs", "threading")
#: The issue 6 limit on ``--quick`` [s].
QUICK_LIMIT_S = 120.0
#: Seconds over which ``--quick`` samples the cores that other processes keep busy before a
#: measurement (``/proc/stat``); full runs take :data:`FULL_BUSY_INTERVAL_S`. The threading
#: section records the one used (``busy_interval_s``) and the page states it.
QUICK_BUSY_INTERVAL_S = 0.2
#: The same for full runs [s].
FULL_BUSY_INTERVAL_S = 0.5


#: The common basis of cost [T0]: the default env step. A scene row's ``us_per_step`` is per
#: step of its own ``dt``; ``us_per_005_T0`` (:func:`us_per_005_t0`) is per 0.05 T0 of
#: simulated time, the figure that compares rows of different ``dt``.
COST_DT = 0.05


def us_per_005_t0(us_per_step: float, dt: float) -> float:
    """Microseconds per :data:`COST_DT` of simulated time of a run that took ``us_per_step``
    per step of ``dt`` [T0]: ``us_per_step * 0.05 / dt``."""
    return us_per_step * COST_DT / dt


def fmt_rate(x) -> str:
    """A rate [1/s] with thousands separators, ``-`` for None."""
    return "-" if x is None else f"{x:,.0f}"


def fmt_time(s: float) -> str:
    """A duration [s] in us, ms or s."""
    if s < 1e-3:
        return f"{s * 1e6:.1f} us"
    if s < 1.0:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def fmt_e(x, spec=".1e") -> str:
    """A number in ``spec`` format; ``-`` for None, ``inf`` for an infinite float."""
    import math

    if x is None:
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return format(x, spec)


def closed_form_cell(v) -> str:
    """``static tip error / omega_1^2 relative error`` of one N, or ``-``."""
    return "-" if v is None else f"{fmt_e(v['static_tip'])} / {fmt_e(v['omega2_rel'])}"


def md_table(head, rows) -> list:
    """The lines of a markdown table (and a blank line)."""
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def json_default(x):
    """``json.dumps`` fallback: numpy arrays and scalars to Python, anything else to str."""
    import numpy as np

    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return str(x)


def rss_mb() -> float:
    """Peak resident memory of this process [MB]."""
    import resource
    import sys

    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2**20
