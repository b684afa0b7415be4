"""Flops per rod-step of the modal (Ritz, two-stage Gauss) step, counted from the kernels'
loops (issue 14), with the iteration counts measured on the run.

The count (``+ - * /`` one flop each, a ``sin``/``cos`` counted as :data:`TRANSCENDENTAL`
flops; ``N`` mode coefficients, ``G`` Gauss nodes, ``n = N + 1`` coordinates, read off the
loops of ``dynamics/model_residual.py``, ``dynamics/model_matrices.py`` and
``dynamics/integrators.py``):

- ``residual`` (one stage): node angles ``G (6N + 3)`` and ``2G`` transcendentals, the four
  cumulative integrals ``8 G^2``, two ``4 G^2`` more, node work ``~77 G``, the modal
  projection ``2 N G + 2 N``: ``16 G^2 + G (8N + 80) + 2N``;
- ``mass_and_stiffness`` (one Jacobian): node angles ``G (2N + 12)`` and ``2G``
  transcendentals, ``4 G^2 + 6 G``, the mode columns ``5 N G^2``, ``M``/``K`` rows
  ``7 N G + 4 G N (N + 1)``;
- the Newton matrix of the two stages ``24 n^2`` and its LU factorization ``(2/3)(2n)^3``;
  each Newton sweep: two residuals, one LU solve ``2 (2n)^2`` and ``~14 n`` updates;
- each substep ``~12 n`` (stage predictor, end point); each env step, the tip position and
  the energies (a residual's worth, ``R``) and the quasi-static reference (not counted).

The Newton sweeps, Jacobians and substeps per env step are read from the integrator's
counters (``work[INFO_NEWTON]``, ``work[INFO_JACOBIANS]``, ``work[INFO_SUBSTEPS]``) over a
random-action run of the vector env (after a warm-up past the cheap first steps of the
episodes: ``benchmarks.env_batch``), so the figure follows the error control's actual work.
It is an estimate (loop bodies counted by hand, branches and index arithmetic left out).
"""

from __future__ import annotations

import numpy as np

__all__ = ["TRANSCENDENTAL", "residual_flops", "jacobian_flops", "count"]

#: Flops charged for one ``sin`` or ``cos`` (a polynomial of about this many operations).
TRANSCENDENTAL = 15


def residual_flops(N: int, G: int) -> float:
    """Flops of one ``dynamics.model.residual`` call."""
    return 16 * G * G + G * (8 * N + 80) + 2 * N + 2 * G * TRANSCENDENTAL


def jacobian_flops(N: int, G: int) -> float:
    """Flops of one Newton matrix: ``mass_and_stiffness``, assembly and LU of ``2n x 2n``."""
    n = N + 1
    ms = (G * (2 * N + 12) + 2 * G * TRANSCENDENTAL + 4 * G * G + 6 * G + 5 * N * G * G
          + 7 * N * G + 4 * G * N * (N + 1))
    return ms + 24 * n * n + (2.0 / 3.0) * (2 * n) ** 3


def count(model: str = "modal", n_steps: int = 200, B: int = 64, seed: int = 0,
          warmup: int = 0) -> dict:
    """Flops per rod-step of ``model`` on ``RodSleeve/Restabilize-v0`` (random actions,
    ``B`` rods, ``n_steps`` steps counted after ``warmup`` uncounted ones): the formula of the module docstring with the measured
    counters. ``model="quasistatic"`` has no modal step: ``flops`` None (its closed-form
    Newton on elliptic integrals is not counted). For ``"auto"``, the dynamic steps' share
    (``info["dynamic_active"]``) times the modal cost of those steps."""
    import gymnasium

    import envs  # noqa: F401
    from dynamics import integrators as integ

    if model == "quasistatic":
        return dict(model=model, flops=None, note="no modal step; not counted")
    vec = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=B,
                             vectorization_mode="vector_entry_point", model=model)
    u = vec.unwrapped
    N, G = u._margs[3].shape  # phi (N, G)
    vec.reset(seed=seed)
    rng = np.random.default_rng(seed)
    tot = dict(newton=0.0, jac=0.0, sub=0.0, dyn=0.0, rows=0)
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
        tot["dyn"] += dyn.sum()
        tot["rows"] += B
    vec.close()
    tot = {k: float(v) for k, v in tot.items()}
    nd = max(tot["dyn"], 1.0)
    newton, jac, sub = tot["newton"] / nd, tot["jac"] / nd, tot["sub"] / nd
    n = N + 1
    R = residual_flops(N, G)
    per_dyn = (newton * (2 * R + 2 * (2 * n) ** 2 + 14 * n) + jac * jacobian_flops(N, G)
               + sub * 12 * n + R)
    share = tot["dyn"] / tot["rows"]
    return dict(model=model, N=int(N), G=int(G), newton_per_step=newton,
                jacobians_per_step=jac, substeps_per_step=sub, dynamic_share=share,
                flops_per_dynamic_step=per_dyn, flops=per_dyn * share,
                transcendental_flops=TRANSCENDENTAL)
