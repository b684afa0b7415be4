"""A curriculum of env arguments over a training run (issue 13): easier success tests first.

Why. On the robust Restabilize config most seeds arrive at ``p_goal`` with the rod vibrating
and ring down for 50-75 T0 before the settle test (``settle_tol`` 0.01 lbar) passes
(docs/training.md, "Why robust seeds fail"). With a looser test early on (``settle_tol``
0.05, say), fast arrivals count as successes, so the time and progress terms can push towards
them; tightening the test in stages to the true task's value then asks for the careful
arrival.

What. The ``curriculum`` entry of a config (the ``rodsleeve`` section) is a list of stages::

    curriculum:
      - {until: 0.3, env_kwargs: {settle_tol: 0.05}}
      - {until: 0.6, env_kwargs: {settle_tol: 0.025}}

Stage ``i`` trains on the config's ``env_kwargs`` updated by the stage's ``env_kwargs`` until
``until * n_timesteps`` environment steps; after the last stage the config's own
``env_kwargs`` (the true task) apply. ``until`` values rise strictly in (0, 1). The switch
happens at the end of the first rollout at or past the boundary (:class:`CurriculumCallback`):
the training env is rebuilt (seed ``seed + STAGE_SEED_STRIDE * stage``, the config's scene
ranges, delay and noise) and put under the same ``VecNormalize``
(``VecNormalize.set_venv``), so the observation and return statistics carry over; the episodes
in flight are cut (the rollout's returns were already computed, bootstrapped from the
critic). Validation, the best model and every evaluation use the config's ``env_kwargs``
alone: always the true task.
"""

from __future__ import annotations

import csv
import pathlib

import numpy as np

__all__ = ["STAGE_SEED_STRIDE", "CurriculumCallback", "check_curriculum", "stage_env_kwargs"]

#: The env of stage ``i`` is seeded ``seed + STAGE_SEED_STRIDE * i`` (its own episodes).
STAGE_SEED_STRIDE = 100_003


def check_curriculum(entry, env_args=None) -> list[dict]:
    """The ``curriculum`` entry as a list of ``{"until": float, "env_kwargs": dict}``
    (``[]`` for ``None`` or an empty list); a ``ValueError`` naming the key otherwise.
    ``env_args``: the env argument names allowed in a stage's ``env_kwargs`` (their values
    are checked by the env when :func:`training.train.train` builds each stage's env)."""
    from dynamics.validation import check_real

    if entry is None:
        return []
    if not isinstance(entry, list | tuple):
        raise ValueError(  # noqa: TRY004
            f"curriculum = {entry!r} is not allowed; allowed: a list of "
            "{until: fraction in (0, 1), env_kwargs: {argument: value}}"
        )
    out, last = [], 0.0
    for i, stage in enumerate(entry):
        where = f"curriculum[{i}]"
        if not isinstance(stage, dict) or set(stage) != {"until", "env_kwargs"}:
            keys = sorted(stage) if isinstance(stage, dict) else stage
            raise ValueError(
                f"{where} = {keys!r} is not allowed; allowed: a mapping with exactly the keys "
                "'until' (fraction of n_timesteps) and 'env_kwargs'"
            )
        until = stage["until"]
        if isinstance(until, bool | str):
            raise ValueError(f"{where}.until = {until!r} is not allowed; allowed: a number")
        until = check_real(f"{where}.until", until, 0.0, 1.0)
        if not (last < until < 1.0):
            raise ValueError(
                f"{where}.until = {until!r} is not allowed; allowed: in ({last:g}, 1), "
                "larger than the stage before"
            )
        kwargs = stage["env_kwargs"]
        if not isinstance(kwargs, dict) or not kwargs:
            raise ValueError(
                f"{where}.env_kwargs = {kwargs!r} is not allowed; allowed: a non-empty "
                "mapping of env arguments"
            )
        for key in kwargs:
            if env_args is not None and key not in env_args:
                raise ValueError(
                    f"{where}.env_kwargs has the key {key!r}, which is not an env argument; "
                    f"allowed: {sorted(env_args)}"
                )
        out.append({"until": until, "env_kwargs": dict(kwargs)})
        last = until
    return out


def stage_env_kwargs(cfg: dict, stage: int) -> dict:
    """The env arguments of ``stage`` (0-based; ``len(curriculum)``: the true task)."""
    stages = check_curriculum(cfg.get("curriculum"))
    base = dict(cfg.get("env_kwargs") or {})
    if stage < len(stages):
        base.update(stages[stage]["env_kwargs"])
    return base


def _stage_at(stages, fraction: float) -> int:
    """The stage that holds at ``fraction`` of the budget."""
    return next((i for i, s in enumerate(stages) if fraction < s["until"]), len(stages))


def curriculum_callback(cfg, total, venv, build_env, seed, run_dir):
    """The SB3 callback of a run's curriculum (None without one); ``build_env(env_kwargs,
    seed)`` builds the training env of a stage without ``VecNormalize``."""
    stages = check_curriculum(cfg.get("curriculum"))
    if not stages:
        return None
    from stable_baselines3.common.callbacks import BaseCallback

    class _Curriculum(CurriculumCallback, BaseCallback):
        pass

    return _Curriculum(cfg, stages, total, venv, build_env, seed, run_dir)


class CurriculumCallback:
    """Switches the training env to the next stage at the end of a rollout (mixed into SB3's
    ``BaseCallback`` by :func:`curriculum_callback`, so that SB3 is imported only when
    training). Writes ``curriculum.csv`` (stage, timesteps, settle_tol, straight_tol, the
    stage's env_kwargs) into the run folder and logs ``curriculum/stage``."""

    def __init__(self, cfg, stages, total, venv, build_env, seed, run_dir):
        super().__init__()
        self.cfg, self.stages, self.total = cfg, stages, int(total)
        self.venv, self.build_env, self.seed = venv, build_env, int(seed)
        self.stage = 0
        self.path = pathlib.Path(run_dir) / "curriculum.csv"
        with open(self.path, "w", newline="", encoding="utf-8") as fh:
            csv.writer(fh).writerow(["stage", "timesteps", "settle_tol", "straight_tol",
                                     "env_kwargs"])
        self._write_row(0)

    def _write_row(self, timesteps):
        from envs.base import COMMON_ARGUMENTS

        kw = stage_env_kwargs(self.cfg, self.stage)
        extra = self.stages[self.stage]["env_kwargs"] if self.stage < len(self.stages) else {}
        tols = [kw.get(k, COMMON_ARGUMENTS[k]) for k in ("settle_tol", "straight_tol")]
        with open(self.path, "a", newline="", encoding="utf-8") as fh:
            csv.writer(fh).writerow([self.stage, timesteps, *tols, repr(extra)])

    def _on_step(self):
        return True

    def _on_rollout_end(self):
        self.logger.record("curriculum/stage", self.stage)
        stage = _stage_at(self.stages, self.num_timesteps / self.total)
        if stage == self.stage:
            return
        self.stage = stage
        new = self.build_env(stage_env_kwargs(self.cfg, stage),
                             self.seed + STAGE_SEED_STRIDE * stage)
        model = self.model
        if hasattr(self.venv, "obs_rms"):  # VecNormalize: keep its statistics
            old, self.venv.venv = self.venv.venv, None
            self.venv.set_venv(new)
        else:
            old, self.venv = self.venv, new
            model.env = new
        old.close()
        model._last_obs = model.env.reset()
        model._last_episode_starts = np.ones(model.env.num_envs, dtype=bool)
        if hasattr(model, "_last_original_obs"):  # off-policy algorithms
            orig = getattr(model.env, "get_original_obs", None)
            model._last_original_obs = orig() if orig is not None else model._last_obs
        self._write_row(self.num_timesteps)
