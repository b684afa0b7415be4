"""The project's benchmarks, apart from the library (as numpy's and scipy's ``benchmarks/``).

``rodsleeve bench`` (:mod:`benchmarks.cli`) runs every section and writes the report:

- :mod:`benchmarks.oracle`: the closed-form oracle's speed (issue 2);
- :mod:`benchmarks.scenes` and :mod:`benchmarks.speed_error`: error against cost of every
  model on fixed scenes (the table behind ``model="auto"``);
- :mod:`benchmarks.model`: the dynamic model, one rod and batched, against ``solve_ivp``;
- :mod:`benchmarks.peers`: plain ``solve_ivp`` and PyElastica at equal error;
- :mod:`benchmarks.env_speed`: env steps per second;
- :mod:`benchmarks.targets`, :mod:`benchmarks.report`, :mod:`benchmarks.page`,
  :mod:`benchmarks.page_speed`: the targets table, the printed tables, the figures and
  ``docs/benchmarks.md``.

A new benchmark goes in a new module here, with a ``_section_<name>`` runner in
:mod:`benchmarks.cli` (see docs/architecture.md). Benchmarks print figures; tests assert
nothing about times. Importing this package imports nothing heavy.
"""
