"""CPU time of whole ``simulate`` calls on the standard scene (prints figures; no assertions):
``python -m benchmarks.simulate_call [label]``.

The standard scene (q 0.3, alpha 20 deg, lhat 0.5, c 0.05, p ramped 0 -> 0.9 over 20 T0, 400 env
steps of 0.05 T0) through the public ``simulate``: at the defaults (the global time check at
N = 4, tol against tol / 4, then the modal selection N = 4 -> 6: three rollouts) and with
``n_modes=6`` (one rollout, no check). Best of 5 calls in ``time.process_time``, beside the
integration alone (``wall_time``: the rollouts' compiled loops); the difference is the Python
of the call (controls on the grid, outputs, the result).
"""

from __future__ import annotations

import math
import sys
import time

from dynamics.simulation import ramp, simulate


def main(argv=None):
    label = (argv if argv is not None else sys.argv[1:] or ["simulate"])[0]
    args = (0.3, math.radians(20), 0.5, 0.05)
    for kw in ({}, {"n_modes": 6}):
        simulate(*args, p=ramp(0.9, 20.0), t_end=20.0, **kw)    # compile, warm
        best, wall = 1e9, 1e9
        for _ in range(5):
            t0 = time.process_time()
            r = simulate(*args, p=ramp(0.9, 20.0), t_end=20.0, **kw)
            el = time.process_time() - t0
            if el < best:
                best, wall = el, r.wall_time
        print(f"{label} {kw or 'defaults'}: {best * 1e3:.1f} ms CPU, {400 / best:,.0f} env steps/s; "
              f"integration {wall * 1e3:.1f} ms; N {r.n_modes}, tried {r.modes_tried}")


if __name__ == "__main__":
    main()
