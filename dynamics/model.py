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

Where the code lives (this module re-exports every name, so importers use ``dynamics.model``):

- :mod:`dynamics.model_layout`: the packed layouts (``PARAMS_LAYOUT``, ``SETTINGS_LAYOUT`` and
  the generated ``PARAM_*``/``SET_*``), :class:`RodModel`, state and work sizes;
- :mod:`dynamics.model_tables`: quadrature, integration matrix, mode tables,
  :func:`mode_values`, :func:`make_model`, :func:`make_params`, :func:`initial_state`,
  :func:`check_state`;
- :mod:`dynamics.model_residual`: the kernels' shared node helpers, :func:`residual`,
  :func:`potential_gradient`;
- :mod:`dynamics.model_matrices`: :func:`mass_matrix`, :func:`stiffness_matrix`,
  :func:`mass_and_stiffness`, :func:`acceleration`, the dense solvers;
- :mod:`dynamics.model_outputs`: energies, tip, exit moment, configurational force, shape;
- :mod:`dynamics.model_statics`: :func:`solve_static`, :func:`linearize`,
  :func:`project_rotation`.

numba's on-disk cache is keyed by a hash of every kernel file (:mod:`dynamics._numba_cache`):
an edit of any of these modules recompiles the kernels that call them.

Derived outputs (all numba): :func:`tip_position`, :func:`tip_rotation`,
:func:`exit_moment`, :func:`configurational_force`, :func:`energies`,
:func:`outside_shape`, :func:`potential_gradient`, :func:`stiffness_matrix`,
:func:`mass_matrix`, :func:`acceleration`. Python level: :func:`solve_static` (Newton on the
discrete model's own equilibrium), :func:`linearize` (``M, K`` and ``omega^2/Omega^2`` about
any state), :func:`project_rotation` (modal coefficients of a given ``theta(xi)``).
"""

from __future__ import annotations

from . import model_layout as _layout
from .model_layout import (DEFAULT_SETTINGS, MAX_MODES, N_PARAMS, N_SETTINGS, OMEGA_UNIT,
                           PARAMS_LAYOUT, RodModel, SETTINGS_LAYOUT, make_work, n_modes_of,
                           state_size, work_size)
from .model_tables import (check_state, default_quadrature, initial_state, make_model, make_params,
                           mode_values)
from .model_residual import potential_gradient, residual
from .model_matrices import acceleration, mass_and_stiffness, mass_matrix, stiffness_matrix
from .model_outputs import (configurational_force, energies, exit_moment, outside_shape,
                            tip_position, tip_rotation)
from .model_statics import Linearization, StaticResult, linearize, project_rotation, solve_static

# private names, re-exported for the importers of this module (dynamics.integrators,
# envs._kernels, tests) so that the split changed no import
from .model_layout import _NODE_ROWS, _work_size  # noqa: F401
from .model_tables import _check_alpha, _check_params, _integration_matrix  # noqa: F401
from .model_tables import _legendre_table, _mode_table  # noqa: F401
from .model_residual import _cum2, _node_rows, _shape_preamble, _shape_rows  # noqa: F401
from .model_matrices import _cholesky_solve_inplace, _lu_factor, _lu_solve  # noqa: F401
from .model_statics import _STATIC_MESSAGES, _static_newton  # noqa: F401

# the generated index constants PARAM_* and SET_* (one per row of the layouts)
globals().update({name: getattr(_layout, name) for name in _layout.INDEX_NAMES})

__all__ = [
    "RodModel", "make_model", "make_params", "make_work", "work_size", "state_size",
    "initial_state", "n_modes_of", "residual", "mass_matrix", "stiffness_matrix",
    "potential_gradient", "acceleration", "mass_and_stiffness", "energies", "tip_position",
    "tip_rotation",
    "exit_moment", "configurational_force", "outside_shape", "mode_values",
    "solve_static", "StaticResult", "linearize", "Linearization", "project_rotation",
    "check_state", "N_PARAMS", "PARAM_SPRING", "PARAM_INSIDE_LENGTH", "PARAM_DAMPING",
    "MAX_MODES", "OMEGA_UNIT",
    # public names the importers use that the list above missed
    "DEFAULT_SETTINGS", "N_SETTINGS", "PARAMS_LAYOUT", "SETTINGS_LAYOUT", "default_quadrature",
    *(name for name in _layout.INDEX_NAMES if not name.startswith("PARAM_")),
]
