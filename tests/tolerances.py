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
#: a root near zero (close to a fold) is compared relative to max(|root|, this * |omega_2^2|).
STABILITY_ROOT_FLOOR = 1e-3
#: tip rotation [rad] where omega_1^2 crosses zero against the extremum of p(theta_l).
STABILITY_FOLD_THETA_RAD = 1e-7
#: load p where the straight rod's omega_1^2 crosses zero against p (1 - p)^2 = 4 / (27 q)
#: (lowest_omega2 is accurate to ~1e-7 of the spring-mass scale; d omega_1^2 / dp is of that
#: scale over p_cr, so p_zero is good to ~1e-7 p_cr).
STABILITY_BIFURCATION_P = 1e-7
#: small outside length (L <= 0.015): omega_j^2 L^4 / beta_j^4 against the first-order
#: Rayleigh correction 1 - c_j P cos(alpha) L^2 (the neglected terms are O((P L^2)^2)), and
#: omega_1^2 (1 + lhat) against the quasi-static axial stiffness from the closed form.
STABILITY_SMALL_L_REL = 1e-6
#: omega_1^2 at theta_l = 1e-8 on the root arriving at full insertion, relative to the
#: spring-mass limit k / (1 + lhat) (the gap closes like sqrt(theta_l): ~1e-4 there).
STABILITY_FULL_INSERTION_GAP = 1e-3
#: the close-roots case: the axial and first bending roots split by about 1e-5 relative;
#: both methods must find them at least MIN apart (a merged pair would be 0) and at most MAX
#: (the case must be a close one).
STABILITY_CLOSE_SPLIT_MIN = 1e-6
STABILITY_CLOSE_SPLIT_MAX = 1e-3

# --- oracle: paths and maps (issue 2) ----------------------------------------------------
#: every path point is an equilibrium: |lambda (1 - l_eq) - (K - F)| relative to K - F.
PATH_RESIDUAL_REL = 1e-10
#: the end of a restabilizing path is full insertion: |theta_l|, |u2|, |1 - l_eq|.
FULL_INSERTION_ABS = 1e-12
#: Carlson elliptic integrals against scipy, relative.
ELLIPTIC_REL = 1e-13
#: Carlson's R_F and R_D themselves (default and fast convergence tests, and the fused pair)
#: against mpmath at 30 digits, relative: a few ulp (measured 5.8e-16; a convergence test of
#: 0.05 instead of 2.5e-3 leaves 4e-11).
CARLSON_REL = 1e-15
#: largest deflection at alpha_max as the limit of restabilizing paths from below.
MAX_DEFLECTION_LIMIT = 1e-5

# --- environments (issue 4) --------------------------------------------------------------
#: quasi-static continuation: every state is a root of the closed-form residual (relative to
#: K - F) and is the oracle's first equilibrium (tip rotation, rad).
QS_RESIDUAL_REL = 1e-9
QS_THETA_VS_ORACLE = 1e-8
#: a snap is detected within one schedule step of the oracle's snap load (the schedule step
#: itself is the resolution); the rotation after it is the far root at the detected load.
QS_SNAP_THETA = 1e-8
#: a slow damped ramp (p from 0 to p_goal over 160 T0) follows the oracle path: the dynamic
#: lag of the axial mode is p_dot cos(alpha) / omega_axial ~ 2.6e-3 lbar (measured 5.1e-3 at
#: twice the rate); 5e-3 catches a wrong branch or a missing configurational force
#: (deflections there reach 0.1 lbar).
ENV_SLOW_RAMP_VS_PATH = 5e-3
#: Track, open-loop oracle schedule: mean |u2 - u_ref| / A at a slow reference (40 T0) must be
#: below this, and at a fast one (5 T0, near the rod's own periods) at least this factor
#: larger (measured: 7e-4 and 0.2 with the modal model).
TRACK_SLOW_MAX = 0.01
TRACK_FAST_OVER_SLOW = 10.0
#: quasistatic Track with the open-loop schedule: exact up to the inversion's bisection.
TRACK_QS_EXACT = 1e-6

# --- dynamic model (issue 3) -------------------------------------------------------------
#: statics: tip error [lbar] of the N = 16 equilibrium against the closed form (issue bound;
#: measured ~1e-15 at q = 0.3, alpha = 20 deg).
MODEL_STATICS_TIP_N16 = 1e-6
#: statics, the stated rate: the tip error falls at least this factor for every two added
#: modes (integrated-Legendre modes, spectral convergence; measured factors 10^2..10^4)
#: until it reaches MODEL_STATICS_FLOOR.
MODEL_STATICS_RATE_PER_TWO_MODES = 10.0
MODEL_STATICS_FLOOR = 1e-12
#: k l_in + F_c - P cos(alpha) in units of k lbar in the N = 24 discrete equilibria, F_c
#: from the model's own exit moment (issue bound; measured <= 1.4e-11; the exit curvature
#: converges slower than the tip: 1e-7 at N = 16 for a loop-like theta_l + alpha = 2.8 rad).
MODEL_AXIAL_BALANCE = 1e-8
#: finite-difference checks of the model's derivatives (gradient, Hessian, Christoffel
#: terms of the mass matrix; central differences with step 1e-6: error ~1e-10 of the scale).
MODEL_FD_REL = 1e-7
#: exact identities of the discrete equations evaluated in floating point (residual linear
#: in the acceleration with slope M; T = u.M.u/2; Lagrange's energy rate).
MODEL_IDENTITY = 1e-12
#: dE/dt along the equations by central differences of the energy (step 1e-6).
MODEL_ENERGY_RATE = 1e-7
#: three lowest omega^2 of the N = 16 linearization against the oracle's shooting method,
#: relative (issue bound; the shooting is accurate to ~1e-7, measured agreement ~5e-8).
MODEL_FREQ_REL = 1e-4
#: slow damped ramps along the oracle's loading path, u2 and l_in [lbar] (issue bound;
#: measured 3e-5 at alpha = 20 deg, 2.6e-4 at 35 deg with N = 6: the quasi-static lag
#: c v / omega_1^2 of the ramp used).
MODEL_SLOW_RAMP = 1e-3
#: relative energy drift over 100 fundamental periods at constant load without damping:
#: reference integrator (DOP853, rtol 1e-9, N = 2; measured 4.7e-12) and env integrator at
#: its defaults (N = 3; measured 1.5e-6), both relative to |E(0)| (issue bounds).
MODEL_DRIFT_REFERENCE = 1e-8
MODEL_DRIFT_ENV = 1e-4
#: exact limits: the straight rod's axial frequency (relative; the discrete model is exact
#: there up to round-off) and the cantilever's beta L = 1.8751, 4.6941 (relative, N = 16;
#: beta is known to 1e-8, Ritz error ~1e-12) (issue bounds).
MODEL_AXIAL_FREQ_REL = 1e-6
MODEL_CANTILEVER_REL = 1e-4
#: the straight perfect rod: p where omega_1^2 of the discrete model vanishes against the
#: closed-form bifurcation p (1 - p)^2 = 4 / (27 q) (the straight rod's Ritz buckling load
#: is exact to ~1e-12 at N = 16).
MODEL_BIFURCATION_P = 1e-8
#: the dynamic buckling of the seeded perfect rod (q = 1.2, slow ramp) sets in after p_b and
#: within this load increment of it (a slow passage through a bifurcation is delayed by
#: ~ (rate log(1/imperfection))^(2/3): measured 0.03 for the ramp used).
MODEL_BUCKLING_DELAY_P = 0.06
#: a straight rod stays straight: |a| and |u2| exactly zero up to round-off.
MODEL_STRAIGHT_ABS = 1e-12
#: the straight rod's axial motion against the spring-mass solution p (1 - cos w t) [lbar]
#: (env integrator, dt = 0.025: Gauss-2's phase error w t (h w)^4 / 720 times the amplitude
#: 0.4 is 2.6e-7 after 17 periods; measured 2.8e-6 at dt = 0.05).
MODEL_AXIAL_MOTION = 1e-6
#: the FE reference trajectories (tests/data/README.md), t <= 5, per column l_in / x_tip /
#: y_tip [lbar]: the FE accuracy stated there plus 5e-5 for our converged model
#: (step: FE 5e-5 / 1e-4 / 2e-4, measured 3.6e-5 / 8.8e-5 / 1.4e-4 at N = 12; ramp: FE
#: 3e-5 / 3e-5 / 7e-5, measured 1.5e-5 / 1.4e-5 / 2.1e-5).
MODEL_FE_STEP = (1e-4, 1.5e-4, 2.5e-4)
MODEL_FE_RAMP = (8e-5, 8e-5, 1.2e-4)
#: the env integrator at tight settings against scipy's DOP853 on the same equations
#: (both converged; measured 8e-9).
MODEL_GAUSS_VS_IVP = 1e-7
#: the env integrator at its defaults on the standard scene (q = 0.3, alpha = 20 deg,
#: lhat = 0.5, c = 0.05, p 0 -> 0.9 over 20 T0, dt = 0.05) against the converged model, tip
#: [lbar] (issue bound; measured 1.3e-4 at the default N = 3, 3.3e-4 at N = 4).
MODEL_ENV_STANDARD_TIP = 1e-3
#: power-balance error of damped / turning-load runs (trapezoidal rule on dt = 0.01 grids:
#: ~ dt^2 x rates; measured ~1e-6).
MODEL_POWER_BALANCE = 1e-4

# --- training (issue 5) --------------------------------------------------------------------
#: the numpy export of an SB3 actor against the SB3 policy's deterministic action (both
#: float32 MLPs with [-1, 1] outputs; only the summation order of the matrix products
#: differs: ~1e-7 per layer; measured <= 4.2e-7 for the shipped policies against their runs).
POLICY_NUMPY_VS_SB3 = 1e-5
#: issue 5's acceptance: the agent's time to restabilize is at least this fraction shorter
#: than that of the best constant-rate ramp (a requirement, not a numerical tolerance).
RESTABILIZE_SPEEDUP_MIN = 0.30
#: Track at a 5 T0 reference: the shipped agent's mean tracking error is at most this
#: fraction of the open-loop oracle schedule's (the issue asks for "beats", i.e. < 1; the
#: margin 0.5 is stated so that a marginal win does not pass; measured 0.058).
TRACK_AGENT_OVER_OPEN_LOOP = 0.5

# --- benchmarks (issue 6) ----------------------------------------------------------------
#: the convergence rates docs/benchmarks.md states for the error figures of `rodsleeve bench`
#: (they must equal benchmarks.speed_error.RATE_CLAIMS, tested). In N (the fine series:
#: each N at its scene's reference substeps, against the reference): spectral on the smooth
#: scenes, at least this factor per two added modes where the error at N is above
#: BENCH_MODES_FLOOR x the factor (the floor: the comparison's own error, ~1e-6). Measured
#: (full run of docs/benchmarks.md) 11x-324x, the least near_insertion N = 4 -> 6 (11x; the
#: quick run does not measure that scene's series), in the quick run 32x-226x; after the step
#: load (every mode excited): algebraic, at least this factor per doubling of N from N = 4 on
#: (measured 18x from N = 4 to 8, 15x from 5 to 10, 8.2x from 6 to 12; 2.3x from N = 2 to 4,
#: before the asymptotic range).
BENCH_MODES_FACTOR_PER_TWO = 10.0
BENCH_MODES_FLOOR = 3e-6
BENCH_MODES_STEP_FACTOR_PER_DOUBLING = 4.0
#: in the time step (N = 4, Newton tolerance 1e-12, against N = 4 at substeps 0.0005 L^2):
#: each halving of the substep scale from 0.05 to 0.0125 gains at least this factor, and the
#: two halvings together at least the second (about h^2: two-stage Gauss converges at its
#: stage order while the higher Ritz modes are unresolved; measured per halving 1.7x-6.8x,
#: together 12x-18x on slow_ramp, fast_ramp, ejecting, the scenes the quick run tests; not
#: claimed after the step load: 2.0x and 2.8x, 5.5x together, in the full run).
BENCH_SUBSTEP_FACTOR_PER_HALVING = 1.5
BENCH_SUBSTEP_FACTOR_TWO_HALVINGS = 8.0
#: without substeps (h = dt), dt 0.05 -> 0.025 on fast_ramp and ejecting (measured 8.4x and
#: 7.9x).
BENCH_DT_FACTOR_LAST_HALVING = 4.0

# ---------------------------------------------------------------- training: sweeps (issue 13)
#: The 95% percentile-bootstrap interval of the mean of 400 normal scores against the normal
#: approximation 1.96 s / sqrt(n): half widths agree to this relative tolerance (bootstrap
#: noise at 4000 replications is about 2%; a missing sqrt(n) or a 68% interval is off by 40%+).
SWEEP_CI_NORMAL_REL = 0.06

# --- error-controlled dynamics (issue 11) -------------------------------------------------
#: measured error <= this x tol at tol = 1e-2, 1e-3, 1e-4 on each scene kind (the issue's 3x)
ERRCTL_PROPORTIONALITY = 3.0
#: order test: halving the substep with every mode resolved divides the error by 16 for the
#: fourth-order Gauss method; accepted band (measured 15.95, 15.99, 16.00; A_12 changed by 1e-4
#: gives 15.9, 4.4, 1.24: the band fails it by 2.7x and 9.7x)
ERRCTL_ORDER_RATIO_LOW = 12.0
ERRCTL_ORDER_RATIO_HIGH = 20.0
#: the temporal references (N fixed, tol 1e-9) agree with tol 1e-10 to this [lbar]
ERRCTL_REFERENCE_SELF = 1e-6
#: undamped constant load, 200 T0 at the defaults: energy spread / peak kinetic energy
ERRCTL_ENERGY_SPREAD = 1e-4
#: energy_drift (power balance on the substeps) of error-controlled runs after ramps
ERRCTL_POWER_BALANCE = 1e-5
#: method="converged" against solve_ivp (DOP853, rtol 1e-11) on short windows [lbar]
ERRCTL_CONVERGED_VS_IVP = 1e-6

# --- envs, benchmark-grade tasks (issue 12) -------------------------------------------------
#: the adaptive model's starting equilibrium (its Newton solve) against solve_static [Ritz
#: coordinates]: both converge to 1e-10 on the same equations.
ENV_AUTO_START_VS_STATIC = 1e-8
#: the same equilibrium's exit coordinate against the closed-form quasi-static one [lbar]:
#: the Ritz discretization error of the auto model's dynamic part (N = 3; measured 1.6e-3 at
#: p = 0.02, q = 0.3, alpha = 20 deg).
ENV_AUTO_START_VS_QUASISTATIC = 5e-3
#: the per-scene cache of the goal load against the oracle at the drawn tilt (linear
#: interpolation on a 0.01 deg grid; measured below 1e-8).
ENV_SCENE_CACHE_GOAL = 1e-7

# --- error-controlled env model (issue 11, env side) ----------------------------------------
#: bang-bang open-loop load pulses on Restabilize: restabilize time of the default env model
#: against model="reference", relative (the issue's 5 %)
ENVERR_RESTABILIZE_TIME_REL = 0.05

# --- env reference model (issue 11, 2026-12-17) ----------------------------------------------
#: model="reference" against N = 12 at time_tol 1e-5 over 10 T0 of bang-bang load pulses
#: (full rate 4 steps in 34) on Restabilize: exit and tip deflection [lbar]. Measured 1.0e-4
#: (u2, against N = 12 at 1e-6); the reference before (N = 16 on fixed substeps 0.05 L^2) was 3.1e-3 off.
ENVERR_REFERENCE_CONVERGED = 5e-4

# --- env spatial error control (issue 11, envs/spatial.py, 2026-12-17) -----------------------
#: the default env model (N chosen for modes_tol = 1e-3, time_tol 1e-3) against the converged
#: run (N = 12, time_tol 1e-5) over 10 T0 of full-rate load pulses (4 steps in 34), exit and tip
#: deflection [lbar]: the issue's 1e-3 at the defaults. Measured 9.6e-4 (default scene, u2:
#: mostly time-stepping error) and 2.4e-4 (q 0.2, alpha 30 deg, lhat 1); N = 4 is 4.3e-3 and
#: 1.9e-3 off there.
ENVSPACE_DEFAULT_VS_CONVERGED = 1e-3
#: the quasi-static fidelity's fast path (qs_step(..., fast=True)) against the reference path:
#: its residual and tip state agree to round-off except where D diverges (pi - theta_l - alpha
#: ~ 1e-7: 1.3e-10 relative measured), and a random load walk of 3000 steps ends on the same
#: equilibria (tip rotation) and statuses.
QS_FAST_RESIDUAL_REL = 1e-9
QS_FAST_WALK_THETA = 1e-10

# --- simulate's event location (2026-12-18) ------------------------------------------------
#: The ejection time [T0] of simulate's defaults against the reference route (solve_ivp's
#: located event, N = 12) on fast ejections. Measured 2.0e-6 (q 0.6, 0.35 rad, lhat 0.3, ramp
#: to 0.8 over 1 T0) and 1.5e-4 (q 0.59, 0.17 rad, lhat 0.71); before the location the
#: kernel's stop at a substep end was 0.011 T0 late there.
SIMULATE_EVENT_TIME = 1e-3
#: How far the last row's exit coordinate at an ejection is past -lhat [lbar] (before: 0.035).
SIMULATE_EVENT_EXIT = 1e-9
