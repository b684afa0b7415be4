"""Flops per rod-step of the modal (Ritz, two-stage Gauss) step, counted from the kernels'
loops (issue 14), with the iteration counts measured on the run.

The count (``+ - * /`` one flop each, a ``sin``/``cos``/``sqrt``/``**`` counted as
:data:`TRANSCENDENTAL` flops; ``N`` mode coefficients, ``G`` Gauss nodes, ``n = N + 1``
coordinates, read off the loops of ``dynamics/model_residual.py``,
``dynamics/model_matrices.py``, ``dynamics/model_outputs.py`` and
``dynamics/integrators.py``):

- ``residual`` (one stage, :func:`residual_flops`): node angles ``G (6N + 3)`` and ``2G``
  transcendentals, the four cumulative integrals ``8 G^2``, two ``4 G^2`` more, node work
  ``~77 G``, the modal projection ``2 N G + 2 N``: ``16 G^2 + G (8N + 80) + 2N``;
- ``mass_and_stiffness`` (one Jacobian, :func:`mass_and_stiffness_flops`): node angles
  ``G (2N + 12)`` and ``2G`` transcendentals, ``4 G^2 + 6 G``, the mode columns ``5 N G^2``,
  ``M``/``K`` rows ``7 N G + 4 G N (N + 1)``;
- a Newton matrix of the two stages ``24 n^2`` and its LU factorization ``(2/3)(2n)^3``
  (:func:`newton_matrix_flops`); each Newton sweep: two residuals, one LU solve
  ``2 (2n)^2`` and ``~14 n`` updates (:func:`sweep_flops`);
- the total energy (``_total_energy`` = ``dynamics.model_outputs._energies_arrays`` plus the
  sum, :func:`energy_flops`): the shape ``2 N G`` and ``2G`` transcendentals, the angular
  velocities ``G (2N + 3)``, two cumulative integrals ``8 G^2``, the kinetic and tip sums
  ``20 G``, ``2N + 23`` and two transcendentals more:
  ``8 G^2 + G (4N + 23) + 2N + 23 + 2 (G + 1)`` transcendentals;
- each env step, the tip position and the energies (a residual's worth, ``R``) and the
  quasi-static reference (not counted).

The two kernels of :func:`dynamics.integrators.step_rod` differ (:func:`step_flops`):

- **fixed substeps** (``settings[SET_TIME_TOL] = 0``, ``_step_fixed``): one Newton matrix
  per Jacobian, ``~12 n`` per substep (stage predictor, end point);
- **error-controlled** (``SET_TIME_TOL > 0``, the envs' default ``time_tol = 1e-3``,
  ``_step_controlled``): each Jacobian builds and factors *two* Newton matrices (for the pair's
  ``h`` and the comparison step's ``H = 2h``); each tried pair of substeps (accepted:
  ``INFO_SUBSTEPS / 2``; rejected: ``INFO_HALVINGS``) evaluates ``_total_energy`` twice (the
  pair's end and the ``H`` step's: the energy and position estimates), makes three Gauss end
  points with their predictors (``3 x 12 n``) and the estimates and the next ``H``
  (``~20`` flops and 3 transcendentals: a ``sqrt``, two ``** 0.25``) (:func:`pair_flops`).
  The rejected pairs' Newton sweeps and Jacobians are in the counters
  (``INFO_NEWTON`` and ``INFO_JACOBIANS`` count every one the kernel makes); a pair rejected
  for a failed Newton solve computes no energies, so charging every rejected pair with them
  is an upper bound by that (rare) amount.

The Newton sweeps, Jacobians, substeps and rejected pairs per env step are read from the
integrator's counters (``work[INFO_NEWTON]``, ``work[INFO_JACOBIANS]``,
``work[INFO_SUBSTEPS]``, ``work[INFO_HALVINGS]``) over a random-action run of the vector env
(after a warm-up past the cheap first steps of the episodes: ``benchmarks.env_batch``), and
the kernel from the env's model settings, so the figure follows the error control's actual
work. It is an estimate (loop bodies counted by hand, branches and index arithmetic left out).
"""

from __future__ import annotations

import numpy as np

__all__ = ["TRANSCENDENTAL", "residual_flops", "mass_and_stiffness_flops",
           "newton_matrix_flops", "jacobian_flops", "sweep_flops", "energy_flops",
           "pair_flops", "step_flops", "count"]

#: Flops charged for one ``sin``, ``cos``, ``sqrt`` or ``**`` (a polynomial of about this many
#: operations).
TRANSCENDENTAL = 15


def residual_flops(N: int, G: int) -> float:
    """Flops of one ``dynamics.model.residual`` call."""
    return 16 * G * G + G * (8 * N + 80) + 2 * N + 2 * G * TRANSCENDENTAL


def mass_and_stiffness_flops(N: int, G: int) -> float:
    """Flops of one ``mass_and_stiffness`` call (the Jacobian's matrices ``M``, ``K``)."""
    return (G * (2 * N + 12) + 2 * G * TRANSCENDENTAL + 4 * G * G + 6 * G + 5 * N * G * G
            + 7 * N * G + 4 * G * N * (N + 1))


def newton_matrix_flops(N: int) -> float:
    """Flops of one Newton matrix of the two stages (``_factor_newton``): assembly ``24 n^2``
    and LU factorization ``(2/3)(2n)^3``."""
    n = N + 1
    return 24 * n * n + (2.0 / 3.0) * (2 * n) ** 3


def jacobian_flops(N: int, G: int, controlled: bool = False) -> float:
    """Flops of one Jacobian: ``mass_and_stiffness`` and the Newton matrices built from it,
    one (fixed substeps) or two (``controlled``: ``h`` and ``H = 2h``)."""
    return mass_and_stiffness_flops(N, G) + (2 if controlled else 1) * newton_matrix_flops(N)


def sweep_flops(N: int, G: int) -> float:
    """Flops of one simplified-Newton sweep: two stage residuals, one LU solve ``2 (2n)^2``,
    ``~14 n`` updates."""
    n = N + 1
    return 2 * residual_flops(N, G) + 2 * (2 * n) ** 2 + 14 * n


def energy_flops(N: int, G: int) -> float:
    """Flops of one ``_total_energy`` (``_energies_arrays`` and the sum of its four terms)."""
    return 8 * G * G + G * (4 * N + 23) + 2 * N + 23 + 2 * (G + 1) * TRANSCENDENTAL


def pair_flops(N: int, G: int) -> float:
    """Flops of one tried substep pair of the error-controlled kernel besides its Newton
    sweeps: two total energies, three Gauss end points with their predictors ``3 x 12 n``,
    the estimates and the next ``H`` (``20`` and 3 transcendentals)."""
    n = N + 1
    return 2 * energy_flops(N, G) + 36 * n + 20 + 3 * TRANSCENDENTAL


def step_flops(N: int, G: int, newton: float, jacobians: float, substeps: float,
               rejected: float = 0.0, controlled: bool = True) -> dict:
    """Flops per env step from the counters per env step (Newton sweeps, Jacobians, accepted
    substeps, rejected pairs or halvings) for the kernel ``step_rod`` runs: ``controlled``
    (``time_tol > 0``) or the fixed substeps. Returns the components and ``total``."""
    n = N + 1
    comp = {"newton_sweeps": newton * sweep_flops(N, G),
            "mass_and_stiffness": jacobians * mass_and_stiffness_flops(N, G),
            "newton_matrices": jacobians * (2 if controlled else 1) * newton_matrix_flops(N)}
    if controlled:
        pairs = 0.5 * substeps + rejected
        comp["pair_energies"] = pairs * 2 * energy_flops(N, G)
        comp["pair_points_and_estimates"] = pairs * (pair_flops(N, G) - 2 * energy_flops(N, G))
    else:
        comp["substep_points"] = substeps * 12 * n
    comp["env_step_outputs"] = residual_flops(N, G)
    comp["total"] = sum(comp.values())
    return comp


def count(model: str = "modal", n_steps: int = 200, B: int = 64, seed: int = 0,
          warmup: int = 0, time_tol: float | None = None) -> dict:
    """Flops per rod-step of ``model`` on ``RodSleeve/Restabilize-v0`` (random actions,
    ``B`` rods, ``n_steps`` steps counted after ``warmup`` uncounted ones): the formula of the
    module docstring (:func:`step_flops`) with the measured counters, for the kernel the
    env's model runs (``time_tol``: the env's argument, None its default 1e-3; 0 the fixed
    substeps). ``model="quasistatic"`` has no modal step: ``flops`` None (its closed-form
    Newton on elliptic integrals is not counted). For ``"auto"``, the dynamic steps' share
    (``info["dynamic_active"]``) times the modal cost of those steps."""
    import gymnasium

    import envs  # noqa: F401
    from dynamics import integrators as integ
    from dynamics.model import SET_TIME_TOL

    if model == "quasistatic":
        return dict(model=model, flops=None, note="no modal step; not counted")
    kw = {} if time_tol is None else {"time_tol": time_tol}
    vec = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=B,
                             vectorization_mode="vector_entry_point", model=model, **kw)
    u = vec.unwrapped
    N, G = u._margs[3].shape  # phi (N, G)
    tol_used = float(u._margs[6][SET_TIME_TOL])  # the model's settings vector
    controlled = tol_used > 0.0
    vec.reset(seed=seed)
    rng = np.random.default_rng(seed)
    tot = dict(newton=0.0, jac=0.0, sub=0.0, rej=0.0, dyn=0.0, rows=0)
    for _ in range(warmup):
        vec.step(rng.uniform(-1.0, 1.0, (B, 1)).astype(np.float32))
    for _ in range(n_steps):
        acts = rng.uniform(-1.0, 1.0, (B, 1)).astype(np.float32)
        _, _, _, _, info = vec.step(acts)
        dyn = np.asarray(info["dynamic_active"]) == 1.0 if model == "auto" else np.ones(B, bool)
        w = u._work
        tot["newton"] += w[dyn, integ.INFO_NEWTON].sum()
        tot["jac"] += w[dyn, integ.INFO_JACOBIANS].sum()
        tot["sub"] += w[dyn, integ.INFO_SUBSTEPS].sum()
        tot["rej"] += w[dyn, integ.INFO_HALVINGS].sum()
        tot["dyn"] += dyn.sum()
        tot["rows"] += B
    vec.close()
    tot = {k: float(v) for k, v in tot.items()}
    nd = max(tot["dyn"], 1.0)
    newton, jac, sub, rej = tot["newton"] / nd, tot["jac"] / nd, tot["sub"] / nd, tot["rej"] / nd
    comp = step_flops(int(N), int(G), newton, jac, sub, rej, controlled=controlled)
    per_dyn = comp.pop("total")
    share = tot["dyn"] / tot["rows"]
    return dict(model=model, N=int(N), G=int(G), time_tol=tol_used,
                kernel="error-controlled" if controlled else "fixed substeps",
                newton_per_step=newton, jacobians_per_step=jac, substeps_per_step=sub,
                rejected_per_step=rej, dynamic_share=share, components=comp,
                flops_per_dynamic_step=per_dyn, flops=per_dyn * share,
                transcendental_flops=TRANSCENDENTAL)
