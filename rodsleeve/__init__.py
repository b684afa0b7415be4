"""rodsleeve: an elastic rod pushed into a tilted sliding sleeve (Bosi et al., PRE 2016).

Importing this package registers the Gymnasium environments (``RodSleeve/Restabilize-v0``,
``RodSleeve/Tilt-v0``, ``RodSleeve/Track-v0``), so that both forms work::

    import gymnasium, rodsleeve
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="quasistatic")
    env = gymnasium.make("rodsleeve:RodSleeve/Restabilize-v0")   # no import needed

and names the main entry points of each layer (loaded on first use, so that ``import
rodsleeve`` stays light):

==========================  ======================================================
``alpha_max``               the largest tilt with restabilization, ``alpha_max(q)``
``equilibria``              every first-mode equilibrium at one load, with stability
``loading_path``            the equilibrium path under an increasing load
``restabilization_map``     the (q, alpha) restabilization region
``simulate``, ``ramp``      the dynamic (Ritz) model under a load history
``RodSleeveParameters``     physical parameters (SI) and their dimensionless groups
``ENV_IDS``                 the registered environment ids
``make_sb3_vec_env``        the native batched env as a stable-baselines3 ``VecEnv``
``main``                    the ``rodsleeve`` command line (``rodsleeve_cli.main``)
==========================  ======================================================

The code lives in the packages ``dynamics`` (physics), ``envs`` (environments), ``training``
(agents) and ``benchmarks``: generic names; docs/envs.md says how to tell if another
installed package shadows them (``rodsleeve.check_packages()`` does it).
"""

from __future__ import annotations

import envs as _envs

__all__ = [
    "ENV_IDS",
    "RodSleeveParameters",
    "__version__",
    "alpha_max",
    "check_packages",
    "equilibria",
    "loading_path",
    "main",
    "make_sb3_vec_env",
    "ramp",
    "restabilization_map",
    "simulate",
]

ENV_IDS = _envs.ENV_IDS

#: Lazily imported names: name -> (module, attribute).
_LAZY = {
    "alpha_max": ("dynamics.equilibrium", "alpha_max"),
    "equilibria": ("dynamics.equilibrium", "equilibria"),
    "loading_path": ("dynamics.equilibrium", "loading_path"),
    "restabilization_map": ("dynamics.equilibrium", "restabilization_map"),
    "simulate": ("dynamics.simulation", "simulate"),
    "ramp": ("dynamics.simulation", "ramp"),
    "RodSleeveParameters": ("dynamics.params", "RodSleeveParameters"),
    "make_sb3_vec_env": ("envs.sb3", "make_sb3_vec_env"),
    "main": ("rodsleeve_cli", "main"),
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    if name == "__version__":
        from rodsleeve_cli import _version

        return _version()
    raise AttributeError(f"module 'rodsleeve' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))


def check_packages() -> dict:
    """Where ``dynamics``, ``envs``, ``training``, ``benchmarks`` and ``rodsleeve_cli`` are
    imported from, and whether each is this project's (beside this package): ``{name:
    (path or None, ours)}``. A package of another project with one of these generic names,
    earlier on ``sys.path``, shows up as ``ours = False``."""
    import importlib.util
    import pathlib

    here = pathlib.Path(__file__).resolve().parents[1]
    out = {}
    for name in ("dynamics", "envs", "training", "benchmarks", "rodsleeve_cli"):
        spec = importlib.util.find_spec(name)
        origin = None if spec is None or spec.origin is None else pathlib.Path(spec.origin)
        ours = origin is not None and origin.resolve().is_relative_to(here) and (
            (origin.parent / "__init__.py").exists() or origin.name == "rodsleeve_cli.py")
        out[name] = (None if origin is None else str(origin), bool(ours))
    return out
