"""Every tolerance the test-suite uses, stated once.

Lengths are in units of ``lbar``, frequencies in ``Omega = 2 pi / T0``, energies in ``B/lbar``.
Each value is tight enough to catch a wrong factor or a wrong branch; tests import from
here and never write a literal tolerance of their own.
"""

# --- oracle: closed-form equilibria (issue 2) -------------------------------------------
#: closed-form tip and shape against a direct numerical solution of the elastica BVP.
CLOSED_FORM_VS_BVP = 1e-8
#: alpha_max(q) [rad] as a root of the fold condition.
ALPHA_MAX_RAD = 1e-9
#: the paper's printed numbers, which carry two or three significant figures.
PAPER_ALPHA_MAX_DEG = 0.02
PAPER_MAX_DEFLECTION = 0.005
PAPER_Q_AT_PEAK = 0.02

# --- oracle: stability (issue 2) --------------------------------------------------------
#: shooting (det H) against the independent discretization, relative, three lowest roots.
STABILITY_METHODS_REL = 1e-6
#: p -> 0 limits (cantilever beta^4, axial spring-mass), relative, at a small load.
STABILITY_LIMIT_REL = 1e-6

# --- oracle: paths and maps (issue 2) ----------------------------------------------------
#: every path point is an equilibrium: |lambda (1 - l_eq) - (K - F)| relative to K - F.
PATH_RESIDUAL_REL = 1e-10
#: the end of a restabilizing path is full insertion: |theta_l|, |u2|, |1 - l_eq|.
FULL_INSERTION_ABS = 1e-12
#: Carlson elliptic integrals against scipy, relative.
ELLIPTIC_REL = 1e-13
#: largest deflection at alpha_max as the limit of restabilizing paths from below.
MAX_DEFLECTION_LIMIT = 1e-5
