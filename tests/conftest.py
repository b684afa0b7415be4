import os
import pathlib

# Small dense eigenproblems (the spectral stability method, the model's linearization) run
# ~5x slower with OpenBLAS's default threading on 2 shared cores than on one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest

DATA = pathlib.Path(__file__).parent / "data"

# Hypothesis: deterministic in CI, a stated budget.
try:
    from hypothesis import settings

    settings.register_profile("ci", derandomize=True, deadline=None, max_examples=40)
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
except ImportError:  # pragma: no cover
    pass


@pytest.fixture(scope="session")
def data_dir():
    return DATA
