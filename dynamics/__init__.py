"""The physics layer of rodsleeve: the oracle, the dynamic model, the quasistatic model.

Threading default (docs/benchmarks.md, section Threading): the batched kernels run on numba's
OpenMP threading layer, whose idle threads spin by default; on a machine shared with other
jobs that spinning steals the core the other thread needs (256-rod batched stepping fell
4-fold). ``OMP_WAIT_POLICY=passive`` is therefore set here, before numba or OpenMP
initialize, unless the variable is already set (the user's value wins) or
``RODSLEEVE_THREADING_DEFAULTS=0``. It acts through ``os.environ``, so it is process-wide:
every OpenMP runtime initialized later in this process (torch's libgomp too, if torch is
imported after ``dynamics``) and every child process inherits it; importing ``dynamics`` after
an OpenMP runtime has started has no effect on that runtime. (Checked: a 2-thread parallel
kernel called every 2 ms used 0.02 s of CPU over 0.65 s with this default, 0.65 s with
libgomp's, whose idle thread spins between the calls.)

numba's cache (:mod:`dynamics._numba_cache`): before any kernel of ``dynamics``, ``envs`` or
``benchmarks`` is decorated, numba's cache is pointed at a per-user folder keyed by a hash of
the kernel sources, so that an edit of a kernel never leaves a kernel that calls it running
stale cached code (``rodsleeve cache info``, ``rodsleeve cache clear``).
"""

import os as _os

if _os.environ.get("RODSLEEVE_THREADING_DEFAULTS", "1") != "0":
    _os.environ.setdefault("OMP_WAIT_POLICY", "passive")

del _os

from . import _numba_cache

_numba_cache.configure()
