r"""Ritz model of the rod with a moving sleeve exit (paper Sec. II and appendix), numba kernels.

Units: ``B = gamma = lbar = 1`` (lengths in ``lbar``, time in ``T0 = lbar^2 sqrt(gamma/B)``,
forces in ``B/lbar^2``, energies in ``B/lbar``). The spring is ``k_hat = 27 pi^2 q / 16`` and
the dead load is ``P_hat = p k_hat`` along ``(-cos alpha, sin alpha)`` in the sleeve frame.

The model
---------
The outside part ``s in [l, 1]`` (``l = l_in(t)``, outside length ``L = 1 - l``) is mapped onto
``xi in [0, 1]`` by ``s = l + xi L`` and its rotation is expanded in ``N`` modes,

.. math::
    \theta(s, t) = \Theta(\xi, t) = \sum_{j=1}^N a_j(t)\,\varphi_j(\xi), \qquad
    \varphi_j'(\xi) = \sqrt{2j-1}\,P_{j-1}(2\xi - 1), \quad \varphi_j(0) = 0,

(integrated Legendre polynomials, orthonormal in the bending energy; the clamp
``theta(l_in) = 0`` of Eq. (equa:BC-exit-point) is built in, the tip condition
``theta'(lbar) = 0`` of Eq. (equa16) is natural). The generalized coordinates are
``(l, a_1 .. a_N)``. A material point of the outside part is at
``r = L \int_0^\xi e(\Theta) d\xi'`` with ``e = (cos, sin)``; the inside part is straight and
moves with velocity ``-l_dot e_x``. The material velocity at fixed ``s`` (with
``d xi/dt|_s = l_dot (xi - 1)/L``) is

.. math::
    v = -\dot l\,[R(\xi) + (1-\xi)\,e(\Theta(\xi))] + L\int_0^\xi n(\Theta)\,\Theta_t\,d\xi',
    \qquad R(\xi) = \int_0^\xi e(\Theta)\,d\xi', \quad n = (-\sin, \cos),

so ``v(xi=0) = -l_dot e_x``, continuous with the inside part. The Lagrangian of paper Sec. II
(kinetic energy Eq. (equa:kinetic-energy) without rotary inertia; bending, spring and dead
load) becomes

.. math::
    T = \tfrac12 (l + \hat l)\,\dot l^2 + \tfrac12 L \int_0^1 |v|^2 d\xi, \qquad
    V = \frac{1}{2L}\sum_j a_j^2 + \tfrac12 \hat k\, l^2
        + \hat P L\, R(1)\cdot(\cos\alpha, -\sin\alpha),

and the equations of motion are Lagrange's equations of ``T`` and ``V`` with the Rayleigh
damping of a viscous force ``-c v`` per unit length on every material point (inside too),
whose generalized force is ``-c M(q) q_dot``:

.. math::
    M(q)\,\ddot q + h(q, \dot q) + c\,M(q)\,\dot q + \nabla V(q) = 0 .

No force is added at the exit: the configurational force ``F_c = M^2/(2B)`` (Eq. config) is
contained in ``dV/dl = |a|^2/(2L^2) + k l - P R(1).d``; at an equilibrium of the continuum this
is the axial balance ``k l_eq + F_c = P cos(alpha)`` (Eq. sys:equilibrium-bcnd), and the
discrete model reproduces it to its discretization error (tests).

The integrals over ``xi`` use ``G`` Gauss-Legendre nodes (default ``G = N + 1``), the
cumulative integrals ``int_0^xi`` the spectral integration matrix on those nodes. ``T``,
``V`` and all their derivatives are computed from the same discrete formulas, so the
discrete equations are exactly Lagrange's equations of the discrete ``T`` and ``V``: the
discrete energy is conserved exactly in continuous time without damping (and dissipated at
the rate ``2 c T`` with it).

Residual form, used by every integrator: with ``z`` a trial acceleration,
``res(q, u, z) = M(q) z + h(q, u) + c M(q) u + grad V(q)`` is evaluated matrix-free in
``O(G^2 + N G)`` operations (:func:`residual`); the mass matrix itself (:func:`mass_matrix`,
``O(N G^2)``) is needed only for Newton matrices and linearizations.

Packed layouts (float64, C-contiguous)
--------------------------------------
State, ``(2 (N + 1),)``: ``[l_in, a_1 .. a_N, l_in_dot, a_1_dot .. a_N_dot]``
(``STATE_L = 0``, ``STATE_A = 1``, velocities from ``N + 1``). The tip rotation is ``a_1``
(``varphi_j(1) = delta_j1``).

Parameters per rod, ``(N_PARAMS,) = (3,)``: ``[k_hat, lhat, c]`` (``PARAM_SPRING``,
``PARAM_INSIDE_LENGTH``, ``PARAM_DAMPING``), built by :func:`make_params` from ``q, lhat, c``.

Discretization and integrator settings, shared by a batch: the :class:`RodModel` namedtuple
from :func:`make_model` (nodes, weights, integration matrix, mode values and the ``settings``
vector whose layout is ``SET_*`` below).

Work arrays: every kernel that needs scratch memory takes ``work``, a 1-D float64 array of at
least :func:`work_size` entries (``make_work(model)``), so that kernels never allocate.

The numba kernels do not check their arguments (shapes, finiteness, ranges): the Python
entry points (:func:`make_model`, :func:`make_params`, :func:`initial_state`,
:func:`check_state`, :func:`solve_static`, :func:`linearize`,
:func:`dynamics.integrators.advance`, :func:`dynamics.simulation.simulate`) do, with
:mod:`dynamics.validation`; :func:`dynamics.integrators.step_rod` returns a status code for
bad input instead of computing with it.

Numba's on-disk cache (``cache=True``) keys a compiled function on its own source file only:
after editing this module, remove the ``*.nbi``/``*.nbc`` files under ``dynamics/__pycache__``
and ``envs/__pycache__``, or the kernels of other modules that call these ones (the
integrator, the environments) keep running the old code.

Derived outputs (all numba): :func:`tip_position`, :func:`tip_rotation`,
:func:`exit_moment`, :func:`configurational_force`, :func:`energies`,
:func:`outside_shape`, :func:`potential_gradient`, :func:`stiffness_matrix`,
:func:`mass_matrix`, :func:`acceleration`. Python level: :func:`solve_static` (Newton on the
discrete model's own equilibrium), :func:`linearize` (``M, K`` and ``omega^2/Omega^2`` about
any state), :func:`project_rotation` (modal coefficients of a given ``theta(xi)``).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from .params import spring_stiffness_from_q
from .validation import check_int, check_real

__all__ = [
    "RodModel", "make_model", "make_params", "make_work", "work_size", "state_size",
    "initial_state", "n_modes_of", "residual", "mass_matrix", "stiffness_matrix",
    "potential_gradient", "acceleration", "mass_and_stiffness", "energies", "tip_position",
    "tip_rotation",
    "exit_moment", "configurational_force", "outside_shape", "mode_values",
    "solve_static", "StaticResult", "linearize", "Linearization", "project_rotation",
    "check_state", "N_PARAMS", "PARAM_SPRING", "PARAM_INSIDE_LENGTH", "PARAM_DAMPING",
    "MAX_MODES", "OMEGA_UNIT",
]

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


# ============================================================================ tables
def _legendre_table(x: np.ndarray, m_max: int) -> np.ndarray:
    """``P_m(x)`` for ``m = 0..m_max``, shape (m_max + 1, len(x))."""
    x = np.asarray(x, dtype=float)
    P = np.empty((m_max + 1, x.size))
    P[0] = 1.0
    if m_max >= 1:
        P[1] = x
    for m in range(1, m_max):
        P[m + 1] = ((2 * m + 1) * x * P[m] - m * P[m - 1]) / (m + 1)
    return P


def _mode_table(xi: np.ndarray, n_modes: int) -> np.ndarray:
    """``varphi_j(xi)``, j = 1..N, shape (N, len(xi))."""
    x = 2.0 * np.asarray(xi, dtype=float) - 1.0
    P = _legendre_table(x, n_modes)
    out = np.empty((n_modes, x.size))
    out[0] = 0.5 * (x + 1.0)
    for j in range(2, n_modes + 1):
        out[j - 1] = (P[j] - P[j - 2]) / (2.0 * math.sqrt(2.0 * j - 1.0))
    return out


def _integration_matrix(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Spectral integration matrix on Gauss nodes ``x`` of [-1, 1], mapped to [0, 1]."""
    G = x.size
    P = _legendre_table(x, G)                      # (G + 1, G)
    # coefficients of the interpolant: c_m = (2m+1)/2 sum_g w_g P_m(x_g) f_g
    Vinv = ((2.0 * np.arange(G) + 1.0) / 2.0)[:, None] * P[:G] * w[None, :]
    # int_{-1}^{x} P_m = (P_{m+1} - P_{m-1}) / (2m+1), m >= 1; x + 1 for m = 0
    W = np.empty((G, G))
    W[:, 0] = x + 1.0
    for m in range(1, G):
        W[:, m] = (P[m + 1] - P[m - 1]) / (2 * m + 1)
    return 0.5 * (W @ Vinv)                         # d s = d xi = dx / 2


def default_quadrature(n_modes: int) -> int:
    """Default number of Gauss nodes ``G`` for ``N`` modes (see docs/dynamics.md)."""
    return int(n_modes) + 1


def make_model(n_modes: int, n_quad: int | None = None, *,
               substep_scale: float = DEFAULT_SETTINGS["substep_scale"],
               min_outside_length: float = DEFAULT_SETTINGS["min_outside_length"],
               newton_tol: float = DEFAULT_SETTINGS["newton_tol"],
               max_newton: int = DEFAULT_SETTINGS["max_newton"],
               max_substeps: int = DEFAULT_SETTINGS["max_substeps"],
               max_halvings: int = DEFAULT_SETTINGS["max_halvings"],
               energy_limit: float = DEFAULT_SETTINGS["energy_limit"],
               time_tol: float = DEFAULT_SETTINGS["time_tol"],
               track_power: bool = DEFAULT_SETTINGS["track_power"]) -> RodModel:
    """Build the discretization tables and integrator settings.

    Parameters
    ----------
    n_modes : int
        ``N``, number of rotation modes, in [1, 64].
    n_quad : int, optional
        ``G``, Gauss-Legendre nodes, in [N + 1, 160]; default ``N + 1``.
    substep_scale : float
        ``sigma`` [T0]: the env integrator's substep is at most ``sigma (1 - l_in)^2``, > 0.
    min_outside_length : float
        Full-insertion event threshold on ``1 - l_in`` [lbar], in (0, 0.5].
    newton_tol : float
        Newton stopping tolerance per unit time: a substep ``h`` stops iterating when the
        position-level correction ``h^2 |dz|`` is below ``newton_tol h`` [lbar/T0 or rad/T0],
        in (0, 1e-2]; round-off sets a floor.
    max_newton, max_substeps, max_halvings : int
        Iteration caps (>= 1, >= 1, >= 0).
    energy_limit : float
        Divergence when the kinetic energy exceeds ``energy_limit`` times the energy scale
        ``1 + k_hat (1 + lhat)^2 + P_hat (2 + lhat)``; > 1.
    time_tol : float
        Local error control of the env integrator (:mod:`dynamics.integrators`): the estimated
        error of the exit position and of the tip position [lbar] per unit time [T0] that each
        pair of substeps may commit, in [1e-12, 1e-1]; ``0`` (the default) keeps the fixed
        substeps ``h <= substep_scale (1 - l_in)^2`` of the old integrator. With control on,
        ``substep_scale`` sets only the first trial substep of each env step.
    track_power : bool
        Accumulate, on the integrator's own substeps (Gauss quadrature on its stages), the work
        done on the rod by the time-varying load and by damping (``work[INFO_POWER_WORK]``),
        for the power balance of :func:`dynamics.simulation.simulate`.
    """
    N = check_int("n_modes", n_modes, 1, MAX_MODES)
    G = default_quadrature(N) if n_quad is None else check_int("n_quad", n_quad, N + 1, 160)
    values = {
        "substep_scale": check_real("substep_scale", substep_scale, 0.0, low_open=True,
                                    unit="T0"),
        "min_outside_length": check_real("min_outside_length", min_outside_length, 0.0, 0.5,
                                         low_open=True, unit="lbar"),
        "newton_tol": check_real("newton_tol", newton_tol, 0.0, 1e-2, low_open=True),
        "max_newton": check_int("max_newton", max_newton, 1, 1000),
        "max_substeps": check_int("max_substeps", max_substeps, 1, 10**7),
        "max_halvings": check_int("max_halvings", max_halvings, 0, 30),
        "energy_limit": check_real("energy_limit", energy_limit, 1.0, low_open=True),
        "time_tol": check_real("time_tol", time_tol, 0.0, 1e-1, unit="lbar/T0"),
    }
    if 0.0 < values["time_tol"] < 1e-12:
        raise ValueError(f"time_tol = {time_tol!r} lbar/T0; allowed: 0 (fixed substeps) or "
                         "[1e-12, 0.1]")
    if not isinstance(track_power, (bool, np.bool_)):
        raise ValueError(f"track_power = {track_power!r}; allowed: True or False")
    values["track_power"] = 1.0 if track_power else 0.0
    settings = np.array([float(values[row[1]]) for row in SETTINGS_LAYOUT])
    x, w = np.polynomial.legendre.leggauss(G)
    xi = 0.5 * (x + 1.0)
    weights = 0.5 * w
    integ = _integration_matrix(x, w)
    phi = _mode_table(xi, N)
    j = np.arange(1, N + 1)
    dphi_exit = np.sqrt(2.0 * j - 1.0) * (-1.0) ** (j - 1)
    phi_tip = _mode_table(np.array([1.0]), N)[:, 0]
    return RodModel(np.ascontiguousarray(xi), np.ascontiguousarray(weights),
                    np.ascontiguousarray(integ), np.ascontiguousarray(phi),
                    np.ascontiguousarray(dphi_exit), np.ascontiguousarray(phi_tip), settings)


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


def make_params(q: float, lhat: float = 0.5, damping: float = 0.0) -> np.ndarray:
    """Packed per-rod parameters ``[k_hat, lhat, c]`` from ``q`` (> 0), ``lhat`` (>= 0),
    ``damping`` ``c`` (>= 0, units ``sqrt(gamma B)/lbar^2``)."""
    q = check_real("q", q, 0.0, low_open=True)
    lhat = check_real("lhat", lhat, 0.0)
    c = check_real("damping", damping, 0.0)
    return np.array([spring_stiffness_from_q(q), lhat, c])


def initial_state(model: RodModel, l_in: float = 0.0, coefficients=None) -> np.ndarray:
    """The packed state of a rod at rest: straight (or with modal ``coefficients``)."""
    N = n_modes_of(model)
    state = np.zeros(state_size(N))
    state[0] = check_real("l_in", l_in, None, 1.0, high_open=True)
    if coefficients is not None:
        a = np.asarray(coefficients, dtype=float)
        if a.shape != (N,) or not np.all(np.isfinite(a)):
            raise ValueError(f"coefficients must be {N} finite numbers; got shape {a.shape}")
        state[1:N + 1] = a
    return state


def check_state(model: RodModel, state, lhat: float) -> np.ndarray:
    """Validate a packed state: right length, finite, ``-lhat <= l_in < 1``."""
    N = n_modes_of(model)
    s = np.ascontiguousarray(state, dtype=float)
    if s.shape != (state_size(N),):
        raise ValueError(f"state has shape {s.shape}; allowed: ({state_size(N)},) for N = {N}")
    if not np.all(np.isfinite(s)):
        raise ValueError("state contains NaN or infinite entries; allowed: finite values")
    check_real("l_in (state[0])", s[0], -lhat, 1.0, high_open=True, unit="lbar")
    return s


# ============================================================================ kernels
@numba.njit(cache=True)
def _cum2(S, fx, fy, ox, oy):
    """``ox = S @ fx``, ``oy = S @ fy`` (cumulative integrals on the nodes). Shapes (G,)."""
    G = fx.shape[0]
    for i in range(G):
        ax = 0.0
        ay = 0.0
        for j in range(G):
            s = S[i, j]
            ax += s * fx[j]
            ay += s * fy[j]
        ox[i] = ax
        oy[i] = ay


@numba.njit(cache=True)
def _cum2_t(S, fx, fy, ox, oy):
    """``ox = S.T @ fx``, ``oy = S.T @ fy``. Shapes (G,)."""
    G = fx.shape[0]
    for j in range(G):
        ox[j] = 0.0
        oy[j] = 0.0
    for i in range(G):
        gx = fx[i]
        gy = fy[i]
        for j in range(G):
            s = S[i, j]
            ox[j] += s * gx
            oy[j] += s * gy


@numba.njit(cache=True)
def _node_rows(work, G):
    """The per-node scratch rows, shape (_NODE_ROWS, G), a view of ``work``."""
    return work[8:8 + _NODE_ROWS * G].reshape((_NODE_ROWS, G))


@numba.njit(cache=True)
def _shape_nodes(a, phi, th, cth, sth):
    """``Theta(xi_g)`` and its cosine and sine. ``a`` (N,), ``phi`` (N, G), outputs (G,)."""
    N, G = phi.shape
    for g in range(G):
        t = 0.0
        for j in range(N):
            t += a[j] * phi[j, g]
        th[g] = t
        cth[g] = math.cos(t)
        sth[g] = math.sin(t)


@numba.njit(cache=True, inline="always")
def _shape_preamble(q, model, work):
    """The kernels' common start: the per-node scratch rows ``nw`` (a view of ``work``),
    ``Theta(xi_g)`` with its cosine and sine in rows 0, 1, 2, and the outside length
    ``L = 1 - l_in``. ``q``: coordinates ``(l, a)`` or a packed state (its first ``N + 1``
    entries are read)."""
    phi = model.phi
    N, G = phi.shape
    nw = _node_rows(work, G)
    th = nw[0]
    cth = nw[1]
    sth = nw[2]
    _shape_nodes(q[1:N + 1], phi, th, cth, sth)
    return nw, th, cth, sth, 1.0 - q[0]


@numba.njit(cache=True, error_model='numpy', fastmath={'contract'})
def residual(q, u, z, P, alpha, params, model, work, out):
    r"""Generalized residual ``M(q) z + h(q, u) + c M(q) u + grad V(q)`` (Lagrange's equations).

    Parameters
    ----------
    q, u, z : (N + 1,) float64
        Coordinates ``(l, a)``, velocities and trial accelerations.
    P : float
        Dead load ``P_hat = p k_hat`` [B/lbar^2].
    alpha : float
        Tilt [rad].
    params : (3,) float64
        ``[k_hat, lhat, c]``.
    model : RodModel
    work : (>= work_size,) float64 scratch.
    out : (N + 1,) float64, the residual [B/lbar^2 for the l row, B/lbar for the a rows].

    Notes
    -----
    With ``e, n`` the tangent and normal at the nodes, ``w = Theta_t``, ``psi = sum z_j phi_j``,
    ``v`` the material velocity and ``beta = J z + (d_t J|_xi) u + (c - l_dot/L) v`` the
    projected field, the rows are (``(.)`` = ``int_0^1 . d xi``)

    .. math::
        r_l &= L(J_l\cdot\beta) - L((1-\xi)(v\cdot n) w) + \tfrac12(|v|^2) + \tfrac12\dot l^2
               + (l+\hat l)(\ddot l + c\dot l) + \partial_l V, \\
        r_j &= L(J_j\cdot\beta) + L\dot l((1-\xi)(v\cdot n)\varphi_j) + \partial_{a_j} V,

    with ``J_l = -(R + (1-xi) e)``, ``J_j = L int_0^xi n phi_j``. ``(J_j . beta)`` is evaluated as
    ``L sum_g phi_j n . (S^T (w beta))_g`` so that no mode column is formed.
    """
    k = params[0]
    lhat = params[1]
    c = params[2]
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    N, G = phi.shape
    # scratch rows (one view; rows indexed directly for speed)
    nw = _node_rows(work, G)
    l = q[0]
    L = 1.0 - l
    ld = u[0]
    lz = z[0]
    # nodes: 0 cos, 1 sin, 2 w = Theta_t, 3 psi, 4 n w (x), 5 n w (y)
    for g in range(G):
        t = 0.0
        o = 0.0
        s = 0.0
        for j in range(N):
            f = phi[j, g]
            t += q[1 + j] * f
            o += u[1 + j] * f
            s += z[1 + j] * f
        ct = math.cos(t)
        st = math.sin(t)
        nw[0, g] = ct
        nw[1, g] = st
        nw[2, g] = o
        nw[3, g] = s
        nw[4, g] = -st * o
        nw[5, g] = ct * o
    # 6, 7: R = int e ; 8, 9: V = int n w
    for i in range(G):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for j in range(G):
            sij = S[i, j]
            a0 += sij * nw[0, j]
            a1 += sij * nw[1, j]
            a2 += sij * nw[4, j]
            a3 += sij * nw[5, j]
        nw[6, i] = a0
        nw[7, i] = a1
        nw[8, i] = a2
        nw[9, i] = a3
    # 10, 11: h = n (L psi + (c L - 3 ld) w) - L e w^2
    coef = c * L - 3.0 * ld
    for g in range(G):
        ct = nw[0, g]
        st = nw[1, g]
        o = nw[2, g]
        m1 = L * nw[3, g] + coef * o
        m2 = L * o * o
        nw[10, g] = -st * m1 - ct * m2
        nw[11, g] = ct * m1 - st * m2
    # v (12, 13), beta (14, 15) with H = int h; 16, 17 = w_g beta_g
    cb = lz + (c - ld / L) * ld
    for i in range(G):
        a0 = 0.0
        a1 = 0.0
        for j in range(G):
            sij = S[i, j]
            a0 += sij * nw[10, j]
            a1 += sij * nw[11, j]
        one = 1.0 - xi[i]
        ct = nw[0, i]
        st = nw[1, i]
        jx = nw[6, i] + one * ct
        jy = nw[7, i] + one * st
        nw[12, i] = -ld * jx + L * nw[8, i]
        nw[13, i] = -ld * jy + L * nw[9, i]
        lo = ld * one * nw[2, i]
        b1 = -cb * jx + a0 + lo * st
        b2 = -cb * jy + a1 - lo * ct
        nw[14, i] = b1
        nw[15, i] = b2
        nw[16, i] = wq[i] * b1
        nw[17, i] = wq[i] * b2
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    rl = 0.0
    v2 = 0.0
    ed = 0.0
    L2 = L * L
    for g in range(G):
        # tail integrals T = S^T (w beta) at node g
        tx = 0.0
        ty = 0.0
        for i in range(G):
            sig = S[i, g]
            tx += sig * nw[16, i]
            ty += sig * nw[17, i]
        one = 1.0 - xi[g]
        w = wq[g]
        ct = nw[0, g]
        st = nw[1, g]
        vx = nw[12, g]
        vy = nw[13, g]
        jx = nw[6, g] + one * ct
        jy = nw[7, g] + one * st
        vn = -st * vx + ct * vy
        rl -= w * L * (jx * nw[14, g] + jy * nw[15, g] + one * vn * nw[2, g])
        v2 += w * (vx * vx + vy * vy)
        ed += w * (ct * ca - st * sa)
        nT = -st * tx + ct * ty
        nd = -st * ca - ct * sa
        nw[18, g] = L2 * nT + L * ld * w * one * vn + P * L * w * nd
    a2 = 0.0
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    out[0] = (rl + 0.5 * v2 + 0.5 * ld * ld + (l + lhat) * (lz + c * ld)
              + 0.5 * a2 / L2 + k * l - P * ed)
    for j in range(N):
        acc = 0.0
        for g in range(G):
            acc += phi[j, g] * nw[18, g]
        out[1 + j] = acc + q[1 + j] / L


@numba.njit(cache=True)
def mass_matrix(q, params, model, work, M):
    r"""Mass matrix ``M(q)`` of the kinetic energy ``T = q_dot^T M q_dot / 2`` [gamma lbar].

    .. math::
        M_{ll} = (l + \hat l) + L\,(|J_l|^2), \quad M_{lj} = L\,(J_l\cdot J_j), \quad
        M_{jk} = L\,(J_j\cdot J_k).

    ``q`` (N + 1,), ``params`` (3,), ``work`` scratch, ``M`` (N + 1, N + 1) output.
    """
    lhat = params[1]
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    N, G = phi.shape
    nw, th, cth, sth, L = _shape_preamble(q, model, work)
    Rx = nw[5]
    Ry = nw[6]
    hx = nw[9]
    hy = nw[10]
    base = 8 + _NODE_ROWS * G
    C = work[base:base + 2 * N * G].reshape((N, 2, G))
    l = q[0]
    _cum2(S, cth, sth, Rx, Ry)
    for j in range(N):
        for g in range(G):
            hx[g] = -sth[g] * phi[j, g]
            hy[g] = cth[g] * phi[j, g]
        _cum2(S, hx, hy, C[j, 0], C[j, 1])
    mll = 0.0
    for g in range(G):
        one = 1.0 - xi[g]
        jx = Rx[g] + one * cth[g]
        jy = Ry[g] + one * sth[g]
        mll += wq[g] * (jx * jx + jy * jy)
    M[0, 0] = (l + lhat) + L * mll
    L2 = L * L
    L3 = L2 * L
    for j in range(N):
        acc = 0.0
        for g in range(G):
            one = 1.0 - xi[g]
            jx = Rx[g] + one * cth[g]
            jy = Ry[g] + one * sth[g]
            acc += wq[g] * (jx * C[j, 0, g] + jy * C[j, 1, g])
        M[0, 1 + j] = -L2 * acc
        M[1 + j, 0] = -L2 * acc
        for kk in range(j, N):
            acc = 0.0
            for g in range(G):
                acc += wq[g] * (C[j, 0, g] * C[kk, 0, g] + C[j, 1, g] * C[kk, 1, g])
            M[1 + j, 1 + kk] = L3 * acc
            M[1 + kk, 1 + j] = L3 * acc


@numba.njit(cache=True)
def potential_gradient(q, P, alpha, params, model, work, out):
    r"""``grad V(q)``: ``dV/dl = |a|^2/(2L^2) + k l - P R(1).d`` (contains the configurational
    force), ``dV/da_j = a_j/L + P L (phi_j n . d)``, ``d = (cos alpha, -sin alpha)``.

    ``q`` (N + 1,), ``out`` (N + 1,).
    """
    k = params[0]
    wq = model.weights
    phi = model.phi
    N, G = phi.shape
    nw, th, cth, sth, L = _shape_preamble(q, model, work)
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    ed = 0.0
    a2 = 0.0
    for g in range(G):
        ed += wq[g] * (cth[g] * ca - sth[g] * sa)
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    out[0] = 0.5 * a2 / (L * L) + k * q[0] - P * ed
    for j in range(N):
        acc = 0.0
        for g in range(G):
            acc += wq[g] * phi[j, g] * (-sth[g] * ca - cth[g] * sa)
        out[1 + j] = q[1 + j] / L + P * L * acc


@numba.njit(cache=True)
def stiffness_matrix(q, P, alpha, params, model, work, K):
    r"""Hessian of the potential ``K = d^2 V / dq^2`` [B/lbar^2 ...], (N + 1, N + 1) output.

    .. math::
        K_{ll} = |a|^2/L^3 + \hat k, \quad K_{lj} = a_j/L^2 - P(\varphi_j\,n\cdot d), \quad
        K_{jk} = \delta_{jk}/L - P L(\varphi_j\varphi_k\,e\cdot d).
    """
    k = params[0]
    wq = model.weights
    phi = model.phi
    N, G = phi.shape
    nw, th, cth, sth, L = _shape_preamble(q, model, work)
    ed = nw[3]
    nd = nw[4]
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    a2 = 0.0
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    for g in range(G):
        ed[g] = wq[g] * (cth[g] * ca - sth[g] * sa)
        nd[g] = wq[g] * (-sth[g] * ca - cth[g] * sa)
    K[0, 0] = a2 / (L * L * L) + k
    for j in range(N):
        acc = 0.0
        for g in range(G):
            acc += phi[j, g] * nd[g]
        K[0, 1 + j] = q[1 + j] / (L * L) - P * acc
        K[1 + j, 0] = K[0, 1 + j]
        for kk in range(j, N):
            acc = 0.0
            for g in range(G):
                acc += phi[j, g] * phi[kk, g] * ed[g]
            val = -P * L * acc
            if kk == j:
                val += 1.0 / L
            K[1 + j, 1 + kk] = val
            K[1 + kk, 1 + j] = val


@numba.njit(cache=True, error_model='numpy', fastmath={'contract'})
def mass_and_stiffness(q, P, alpha, params, model, work, M, K):
    """:func:`mass_matrix` and :func:`stiffness_matrix` in one pass (what a Newton matrix
    needs). ``q`` (N + 1,), ``M``, ``K`` (N + 1, N + 1) outputs."""
    k = params[0]
    lhat = params[1]
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    N, G = phi.shape
    nw = _node_rows(work, G)
    base = 8 + _NODE_ROWS * G
    C = work[base:base + 2 * N * G].reshape((2 * N, G))
    l = q[0]
    L = 1.0 - l
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    # rows: 0 cos, 1 sin, 2 J_l x, 3 J_l y, 4 w e.d, 5 w n.d
    for g in range(G):
        t = 0.0
        for j in range(N):
            t += q[1 + j] * phi[j, g]
        ct = math.cos(t)
        st = math.sin(t)
        nw[0, g] = ct
        nw[1, g] = st
        nw[4, g] = wq[g] * (ct * ca - st * sa)
        nw[5, g] = wq[g] * (-st * ca - ct * sa)
    for i in range(G):
        a0 = 0.0
        a1 = 0.0
        for j in range(G):
            a0 += S[i, j] * nw[0, j]
            a1 += S[i, j] * nw[1, j]
        one = 1.0 - xi[i]
        nw[2, i] = -(a0 + one * nw[0, i])
        nw[3, i] = -(a1 + one * nw[1, i])
    # mode columns C_j = int n phi_j (rows 2j, 2j+1)
    for j in range(N):
        for i in range(G):
            a0 = 0.0
            a1 = 0.0
            for m in range(G):
                f = S[i, m] * phi[j, m]
                a0 -= f * nw[1, m]
                a1 += f * nw[0, m]
            C[2 * j, i] = a0
            C[2 * j + 1, i] = a1
    mll = 0.0
    for g in range(G):
        mll += wq[g] * (nw[2, g] * nw[2, g] + nw[3, g] * nw[3, g])
    M[0, 0] = (l + lhat) + L * mll
    L2 = L * L
    L3 = L2 * L
    a2 = 0.0
    for j in range(N):
        a2 += q[1 + j] * q[1 + j]
    K[0, 0] = a2 / L3 + k
    for j in range(N):
        acc = 0.0
        acc2 = 0.0
        for g in range(G):
            acc += wq[g] * (nw[2, g] * C[2 * j, g] + nw[3, g] * C[2 * j + 1, g])
            acc2 += phi[j, g] * nw[5, g]
        M[0, 1 + j] = L2 * acc
        M[1 + j, 0] = L2 * acc
        K[0, 1 + j] = q[1 + j] / L2 - P * acc2
        K[1 + j, 0] = K[0, 1 + j]
        for kk in range(j, N):
            acc = 0.0
            acc2 = 0.0
            for g in range(G):
                acc += wq[g] * (C[2 * j, g] * C[2 * kk, g] + C[2 * j + 1, g] * C[2 * kk + 1, g])
                acc2 += phi[j, g] * phi[kk, g] * nw[4, g]
            M[1 + j, 1 + kk] = L3 * acc
            M[1 + kk, 1 + j] = L3 * acc
            val = -P * L * acc2
            if kk == j:
                val += 1.0 / L
            K[1 + j, 1 + kk] = val
            K[1 + kk, 1 + j] = val


@numba.njit(cache=True)
def _cholesky_solve_inplace(A, b):
    """Solve ``A x = b`` for symmetric positive definite ``A`` (overwritten), ``b`` -> ``x``.

    Returns False if ``A`` is not positive definite.
    """
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for kk in range(j):
            s -= A[j, kk] * A[j, kk]
        if not (s > 0.0):
            return False
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for kk in range(j):
                s -= A[i, kk] * A[j, kk]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for kk in range(i):
            s -= A[i, kk] * b[kk]
        b[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for kk in range(i + 1, n):
            s -= A[kk, i] * b[kk]
        b[i] = s / A[i, i]
    return True


@numba.njit(cache=True)
def acceleration(state, P, alpha, params, model, work, out):
    """Time derivative of the packed state: ``out = [q_dot, q_ddot]`` with
    ``q_ddot = -M^{-1} res(q, q_dot, 0)``. ``state``, ``out`` (2 (N + 1),).

    Returns False if the mass matrix is not positive definite (never for a valid state).
    """
    n = state.shape[0] // 2
    N = n - 1
    G = model.xi.shape[0]
    base = 8 + _NODE_ROWS * G + 2 * N * G
    M = work[base:base + n * n].reshape((n, n))
    zero = work[base + n * n:base + n * n + n]
    r = work[base + n * n + n:base + n * n + 2 * n]
    for i in range(n):
        zero[i] = 0.0
    q = state[:n]
    u = state[n:]
    residual(q, u, zero, P, alpha, params, model, work, r)
    mass_matrix(q, params, model, work, M)
    for i in range(n):
        r[i] = -r[i]
    ok = _cholesky_solve_inplace(M, r)
    for i in range(n):
        out[i] = u[i]
        out[n + i] = r[i]
    return ok


@numba.njit(cache=True)
def energies(state, P, alpha, params, model, work, out):
    """Energies [B/lbar] of a packed state: ``out = [kinetic, bending, spring, load]``.

    ``load = P_hat (x_tip cos alpha - y_tip sin alpha)`` is the dead load's potential, so
    ``kinetic + bending + spring + load`` is conserved at constant load without damping.
    ``out`` (4,).
    """
    lhat = params[1]
    k = params[0]
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    N, G = phi.shape
    n = N + 1
    nw, th, cth, sth, L = _shape_preamble(state, model, work)
    om = nw[3]
    Rx = nw[5]
    Ry = nw[6]
    Vx = nw[7]
    Vy = nw[8]
    hx = nw[9]
    hy = nw[10]
    l = state[0]
    ld = state[n]
    for g in range(G):
        o = 0.0
        for j in range(N):
            o += state[n + 1 + j] * phi[j, g]
        om[g] = o
        hx[g] = -sth[g] * o
        hy[g] = cth[g] * o
    _cum2(S, cth, sth, Rx, Ry)
    _cum2(S, hx, hy, Vx, Vy)
    v2 = 0.0
    xt = 0.0
    yt = 0.0
    for g in range(G):
        one = 1.0 - xi[g]
        vx = -ld * (Rx[g] + one * cth[g]) + L * Vx[g]
        vy = -ld * (Ry[g] + one * sth[g]) + L * Vy[g]
        v2 += wq[g] * (vx * vx + vy * vy)
        xt += wq[g] * cth[g]
        yt += wq[g] * sth[g]
    a2 = 0.0
    for j in range(N):
        a2 += state[1 + j] * state[1 + j]
    out[0] = 0.5 * (l + lhat) * ld * ld + 0.5 * L * v2
    out[1] = 0.5 * a2 / L
    out[2] = 0.5 * k * l * l
    out[3] = P * L * (xt * math.cos(alpha) - yt * math.sin(alpha))


@numba.njit(cache=True)
def tip_position(state, model, work, out):
    """Tip position in the sleeve frame: ``out = [x_tip, y_tip]`` [lbar] (``u1 = x_tip - 1``,
    ``u2 = y_tip``). ``out`` (2,)."""
    wq = model.weights
    phi = model.phi
    N, G = phi.shape
    nw, th, cth, sth, L = _shape_preamble(state, model, work)
    xt = 0.0
    yt = 0.0
    for g in range(G):
        xt += wq[g] * cth[g]
        yt += wq[g] * sth[g]
    out[0] = L * xt
    out[1] = L * yt


@numba.njit(cache=True)
def tip_rotation(state, model):
    """``theta(lbar) = sum_j a_j phi_j(1)`` [rad]."""
    N = model.phi.shape[0]
    t = 0.0
    for j in range(N):
        t += state[1 + j] * model.phi_tip[j]
    return t


@numba.njit(cache=True)
def exit_moment(state, model):
    """Bending moment just outside the exit ``M(l_in+) = B theta'(l_in+)`` [B/lbar]."""
    N = model.phi.shape[0]
    t = 0.0
    for j in range(N):
        t += state[1 + j] * model.dphi_exit[j]
    return t / (1.0 - state[0])


@numba.njit(cache=True)
def configurational_force(state, model):
    """``F_c = M(l_in+)^2 / (2B)`` [B/lbar^2] (paper Eq. config); divide by ``k_hat`` for
    units of ``k lbar``."""
    m = exit_moment(state, model)
    return 0.5 * m * m


@numba.njit(cache=True)
def mode_values(xi, n_modes, out):
    """``varphi_j(xi_i)`` for arbitrary points ``xi`` (M,) in [0, 1]; ``out`` (n_modes, M)."""
    for i in range(xi.shape[0]):
        x = 2.0 * xi[i] - 1.0
        pm2 = 1.0           # P_{j-2}
        pm1 = x             # P_{j-1}
        out[0, i] = 0.5 * (x + 1.0)
        for j in range(2, n_modes + 1):
            pj = ((2 * j - 1) * x * pm1 - (j - 1) * pm2) / j
            out[j - 1, i] = (pj - pm2) / (2.0 * math.sqrt(2.0 * j - 1.0))
            pm2 = pm1
            pm1 = pj


@numba.njit(cache=True)
def outside_shape(state, model, s_grid, theta_out, x_out, y_out):
    """Rotation and position of the outside part at ``xi`` points (M,) in [0, 1]
    (``s = l_in + xi (1 - l_in)``): ``theta`` [rad], ``x, y`` [lbar], each (M,).

    Positions use ``G``-point Gauss quadrature on each ``[0, xi_i]``.
    """
    phi = model.phi
    N, G = phi.shape
    L = 1.0 - state[0]
    xq = model.xi
    wq = model.weights
    M = s_grid.shape[0]
    vals = np.empty((N, 1))
    pt = np.empty(1)
    for i in range(M):
        xi_i = s_grid[i]
        pt[0] = xi_i
        mode_values(pt, N, vals)
        t = 0.0
        for j in range(N):
            t += state[1 + j] * vals[j, 0]
        theta_out[i] = t
        xs = 0.0
        ys = 0.0
        for g in range(G):
            pt[0] = xi_i * xq[g]
            mode_values(pt, N, vals)
            tg = 0.0
            for j in range(N):
                tg += state[1 + j] * vals[j, 0]
            xs += wq[g] * math.cos(tg)
            ys += wq[g] * math.sin(tg)
        x_out[i] = L * xi_i * xs
        y_out[i] = L * xi_i * ys


@numba.njit(cache=True)
def _static_newton(q, P, alpha, params, model, work, tol, max_iter, K, g):
    """Newton on ``grad V(q) = 0`` in place; returns iterations used, or -1 on failure."""
    n = q.shape[0]
    dq = np.empty(n)
    piv = np.empty(n, dtype=np.int64)
    for it in range(max_iter):
        potential_gradient(q, P, alpha, params, model, work, g)
        stiffness_matrix(q, P, alpha, params, model, work, K)
        for i in range(n):
            dq[i] = -g[i]
        if not _lu_factor(K, piv):
            return -1
        _lu_solve(K, piv, dq)
        step = 0.0
        for i in range(n):
            if not math.isfinite(dq[i]):
                return -1
            step = max(step, abs(dq[i]))
        # keep the exit inside (-lhat, 1): damp the step if needed
        fac = 1.0
        if step > 0.5:
            fac = 0.5 / step
        for i in range(n):
            q[i] += fac * dq[i]
        if q[0] >= 1.0 or q[0] < -params[1]:
            return -1
        if step < tol:
            return it + 1
    return -1


@numba.njit(cache=True)
def _lu_factor(A, piv):
    """LU with partial pivoting in place; ``piv`` (n,) receives the pivot rows (an integer
    or a float64 array). False if singular."""
    n = A.shape[0]
    for kk in range(n):
        p = kk
        big = abs(A[kk, kk])
        for i in range(kk + 1, n):
            if abs(A[i, kk]) > big:
                big = abs(A[i, kk])
                p = i
        piv[kk] = p
        if not (big > 0.0):
            return False
        if p != kk:
            for j in range(n):
                tmp = A[kk, j]
                A[kk, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[kk, kk]
        for i in range(kk + 1, n):
            A[i, kk] *= inv
            f = A[i, kk]
            if f != 0.0:
                for j in range(kk + 1, n):
                    A[i, j] -= f * A[kk, j]
    return True


@numba.njit(cache=True)
def _lu_solve(A, piv, b):
    """Solve with the factors of :func:`_lu_factor`; ``b`` overwritten with the solution."""
    n = A.shape[0]
    for kk in range(n):
        p = int(piv[kk])
        if p != kk:
            tmp = b[kk]
            b[kk] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


# ============================================================================ Python level
def _check_alpha(alpha):
    return check_real("alpha", alpha, 0.0, 0.5 * math.pi, high_open=True, unit="rad")


def _check_params(params) -> np.ndarray:
    prm = np.ascontiguousarray(params, dtype=float)
    if prm.shape != (N_PARAMS,):
        raise ValueError(f"params has shape {prm.shape}; allowed: ({N_PARAMS},) "
                         "[k_hat, lhat, c] from make_params")
    check_real("k_hat (params[0])", prm[0], 0.0, low_open=True)
    check_real("lhat (params[1])", prm[1], 0.0)
    check_real("damping (params[2])", prm[2], 0.0)
    return prm


def project_rotation(model: RodModel, theta_of_xi) -> np.ndarray:
    """Modal coefficients ``a`` (N,) of a rotation field ``theta(xi)`` (a callable on arrays,
    ``theta(0) = 0``): the least-squares fit at ``max(2G, 32)`` Gauss points of [0, 1]."""
    N = n_modes_of(model)
    m = max(2 * model.xi.size, 32)
    x, w = np.polynomial.legendre.leggauss(m)
    xi = 0.5 * (x + 1.0)
    A = _mode_table(xi, N)
    th = np.asarray(theta_of_xi(xi), dtype=float)
    if th.shape != xi.shape or not np.all(np.isfinite(th)):
        raise ValueError("theta_of_xi must return finite values, one per point")
    W = 0.5 * w
    return np.linalg.solve((A * W) @ A.T, (A * W) @ th)


@dataclass(frozen=True)
class StaticResult:
    """An equilibrium of the discrete model (``grad V = 0``) at load ``p`` and tilt ``alpha``.

    Attributes
    ----------
    state : ndarray (2 (N + 1),)
        Packed state at rest (velocities zero).
    l_in, u1, u2, theta_tip : float
        Exit position, tip displacements [lbar], tip rotation [rad].
    exit_moment : float
        ``M(l_in+)`` [B/lbar].
    F_c : float
        ``M^2/(2B)`` [B/lbar^2] (divide by ``k_hat`` for units of ``k lbar``).
    axial_balance : float
        ``k_hat l_in + F_c - P_hat cos(alpha)`` [B/lbar^2]: zero for the continuum, the
        discretization error here.
    iterations : int
    success, status, message
        ``status`` 0: converged; 1: Newton failed.
    """

    state: np.ndarray
    p: float
    alpha: float
    l_in: float
    u1: float
    u2: float
    theta_tip: float
    exit_moment: float
    F_c: float
    axial_balance: float
    iterations: int
    success: bool
    status: int
    message: str


_STATIC_MESSAGES = {0: "Converged.", 1: "Newton's method on grad V = 0 did not converge."}


def solve_static(model: RodModel, params, p: float, alpha: float, guess=None, *,
                 tol: float = 1e-13, max_iter: int = 60, continuation_steps: int = 40
                 ) -> StaticResult:
    """An equilibrium of the discrete model by Newton's method on ``grad V(q) = 0``.

    ``guess``: a packed state or coordinates ``(l, a)`` (N + 1,) to start from (e.g. a
    closed-form equilibrium projected with :func:`project_rotation`). Without a guess the
    load is stepped from 0 to ``p`` in ``continuation_steps`` equal steps, starting from
    the straight rod with a small deflection toward the load's transverse component, so
    the result lies on the branch that leaves the unloaded state (for ``alpha > 0``).
    Unstable equilibria are found as well as stable ones (Newton does not care).
    """
    prm = _check_params(params)
    p = check_real("p", p, 0.0)
    alpha = _check_alpha(alpha)
    N = n_modes_of(model)
    n = N + 1
    work = make_work(model)
    K = np.empty((n, n))
    g = np.empty(n)
    P = p * prm[0]
    if guess is not None:
        gq = np.asarray(guess, dtype=float)
        if gq.shape == (2 * n,):
            gq = gq[:n]
        if gq.shape != (n,) or not np.all(np.isfinite(gq)):
            raise ValueError(f"guess must be a packed state ({2 * n},) or coordinates ({n},)")
        q = gq.copy()
        it = _static_newton(q, P, alpha, prm, model, work, tol, max_iter, K, g)
    else:
        q = np.zeros(n)
        it = 0
        for i in range(1, continuation_steps + 1):
            pi = p * i / continuation_steps
            if alpha > 0.0 and i == 1:
                q[1] = 1e-3
            r = _static_newton(q, pi * prm[0], alpha, prm, model, work, tol, max_iter, K, g)
            if r < 0:
                it = -1
                break
            it += r
    state = np.zeros(2 * n)
    state[:n] = q
    ok = it >= 0 and np.all(np.isfinite(q))
    tip = np.empty(2)
    tip_position(state, model, work, tip)
    M = exit_moment(state, model)
    Fc = 0.5 * M * M
    status = 0 if ok else 1
    return StaticResult(state, p, alpha, float(q[0]), float(tip[0] - 1.0), float(tip[1]),
                        float(tip_rotation(state, model)), float(M), float(Fc),
                        float(prm[0] * q[0] + Fc - P * math.cos(alpha)), int(max(it, 0)),
                        bool(ok), status, _STATIC_MESSAGES[status])


@dataclass(frozen=True)
class Linearization:
    """Mass and stiffness matrices of the discrete model about a configuration.

    ``mass`` and ``stiffness`` (N + 1, N + 1): ``T = q_dot^T M q_dot / 2`` and
    ``K = d^2 V / dq^2`` at ``q``. About an equilibrium at rest the linearized equations are
    ``M dq_ddot + c M dq_dot + K dq = 0`` exactly; ``omega2`` are the generalized
    eigenvalues of ``(K, M)`` in units of ``Omega^2 = (2 pi / T0)^2``, ascending
    (negative: unstable), ``modes`` the eigenvectors (columns, M-orthonormal).
    """

    mass: np.ndarray
    stiffness: np.ndarray
    omega2: np.ndarray
    modes: np.ndarray
    success: bool
    status: int
    message: str


def linearize(model: RodModel, state, params, p: float, alpha: float) -> Linearization:
    """``M(q)``, ``K(q)`` and the frequencies ``omega^2 / Omega^2`` about the state's
    configuration at load ``p`` (>= 0) and tilt ``alpha`` [rad]."""
    import scipy.linalg

    prm = _check_params(params)
    s = check_state(model, state, prm[1])
    p = check_real("p", p, 0.0)
    alpha = _check_alpha(alpha)
    n = n_modes_of(model) + 1
    work = make_work(model)
    M = np.empty((n, n))
    K = np.empty((n, n))
    q = s[:n].copy()
    mass_matrix(q, prm, model, work, M)
    stiffness_matrix(q, p * prm[0], alpha, prm, model, work, K)
    w, V = scipy.linalg.eigh(K, M)
    return Linearization(M, K, w / OMEGA_UNIT**2, V, True, 0, "Success.")
