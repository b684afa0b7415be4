"""Packed layouts of the Ritz model (:mod:`dynamics.model`), each declared once, and the
sizes of its state and scratch arrays.

The per-rod parameter vector (:data:`PARAMS_LAYOUT`) and the settings vector
(:data:`SETTINGS_LAYOUT`) are ordered lists from which the index constants ``PARAM_*`` and
``SET_*`` are generated at import; :class:`RodModel` holds the discretization tables and the
settings; :func:`work_size`/:func:`make_work` size the kernels' scratch memory (the per-node
rows :data:`_NODE_ROWS` that :mod:`dynamics.model_residual` and the integrator use first).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from .validation import check_int

#: Largest number of modes accepted by :func:`make_model`.
MAX_MODES = 64
#: Frequency unit ``Omega = 2 pi / T0``: ``omega^2 / Omega^2 = omega^2 / (2 pi)^2``.
OMEGA_UNIT = 2.0 * math.pi

# ---- packed layouts, each declared once: an ordered list from which the index constants
# (PARAM_*, SET_*) are generated at import (tests/test_model_layout.py checks that the kernels
# see these values). Add a field by adding one row.

#: The per-rod parameter vector: (index constant suffix, meaning).
PARAMS_LAYOUT = (
    ("SPRING", "k_hat = k lbar^3 / B"),
    ("INSIDE_LENGTH", "lhat / lbar"),
    ("DAMPING", "c in sqrt(gamma B) / lbar^2"),
)
#: The settings vector (``RodModel.settings``): (index constant suffix, :func:`make_model`
#: keyword, default, meaning). The defaults: see docs/dynamics.md for the measurements.
SETTINGS_LAYOUT = (
    ("SUBSTEP_SCALE", "substep_scale", 0.3,
     "sigma: fixed substep h <= sigma (1 - l_in)^2 [T0]; first trial with error control"),
    ("MIN_OUTSIDE", "min_outside_length", 0.01, "full-insertion event when 1 - l_in <= this"),
    ("NEWTON_TOL", "newton_tol", 2e-5,
     "Newton stops when h^2 |dz|_inf <= tol h [lbar/T0, rad/T0]"),
    ("MAX_NEWTON", "max_newton", 10, "Newton iterations per substep before a halving"),
    ("MAX_SUBSTEPS", "max_substeps", 20000,
     "cap on substeps per env step (accuracy degrades past it)"),
    ("MAX_HALVINGS", "max_halvings", 6, "substep halvings after failed Newton solves"),
    ("ENERGY_LIMIT", "energy_limit", 100.0,
     "divergence if kinetic energy > this x energy scale"),
    ("TIME_TOL", "time_tol", 0.0,
     "local error control: exit/tip position error [lbar] per T0; 0 = fixed substeps"),
    ("TRACK_POWER", "track_power", False,
     "1: accumulate the load's and damping's work on the substeps"),
)
globals().update({"PARAM_" + row[0]: i for i, row in enumerate(PARAMS_LAYOUT)})
globals().update({"SET_" + row[0]: i for i, row in enumerate(SETTINGS_LAYOUT)})
#: The generated names, in layout order (re-exported by :mod:`dynamics.model`).
INDEX_NAMES = (tuple("PARAM_" + row[0] for row in PARAMS_LAYOUT)
               + tuple("SET_" + row[0] for row in SETTINGS_LAYOUT))
N_PARAMS = len(PARAMS_LAYOUT)
N_SETTINGS = len(SETTINGS_LAYOUT)

#: Defaults of the settings, by :func:`make_model` keyword (from :data:`SETTINGS_LAYOUT`).
DEFAULT_SETTINGS = {row[1]: row[2] for row in SETTINGS_LAYOUT}

#: Number of per-node scratch rows the residual uses.
_NODE_ROWS = 19

RodModel = namedtuple(
    "RodModel", ["xi", "weights", "integ", "phi", "dphi_exit", "phi_tip", "settings"])
RodModel.__doc__ = """Discretization tables and integrator settings (shared by a batch of rods).

Fields (float64 arrays; ``N`` modes, ``G`` quadrature nodes):

- ``xi`` (G,): Gauss-Legendre nodes on ``[0, 1]``.
- ``weights`` (G,): their weights (sum 1).
- ``integ`` (G, G): spectral integration matrix, ``(integ @ f)[g] = int_0^xi_g f``, exact for
  polynomials of degree < G.
- ``phi`` (N, G): ``varphi_j(xi_g)``.
- ``dphi_exit`` (N,): ``varphi_j'(0) = sqrt(2j-1) (-1)^(j-1)``.
- ``phi_tip`` (N,): ``varphi_j(1)``.
- ``settings`` (N_SETTINGS,): integrator settings, layout ``SET_*``.
"""


def n_modes_of(model: RodModel) -> int:
    """``N`` of a model."""
    return model.phi.shape[0]


def state_size(n_modes: int) -> int:
    """Length ``2 (N + 1)`` of the packed state."""
    return 2 * (int(n_modes) + 1)


def work_size(model: RodModel) -> int:
    """Scratch floats needed by the kernels for this model (see :func:`make_work`)."""
    N, G = model.phi.shape
    return _work_size(N, G)


@numba.njit(cache=True)
def _work_size(N, G):
    n = N + 1
    m = 2 * n
    # info(8) + nodes + mode columns (2 N G) + integrator: matrices and vectors
    return 8 + _NODE_ROWS * G + 2 * N * G + 4 * n * n + 2 * m * m + 40 * m + 8 * n + 64


def make_work(model: RodModel, batch: int | None = None) -> np.ndarray:
    """Zeroed scratch memory: shape ``(work_size,)``, or ``(batch, work_size)``."""
    size = work_size(model)
    if batch is None:
        return np.zeros(size)
    batch = check_int("batch", batch, 1)
    return np.zeros((batch, size))
