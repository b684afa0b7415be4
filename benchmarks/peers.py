r"""The tools a mechanician would otherwise use, side by side with ours, at equal error.

``python -m benchmarks.peers [--quick] [--json]`` (also ``rodsleeve bench --only
peers``). No Gymnasium. Units: ``B = gamma = lbar = 1`` (lengths in ``lbar``, time in
``T0``, forces in ``B/lbar^2``).

1. **Plain scipy** ``solve_ivp`` on the same equations (the Ritz model's
   ``q_ddot = -M^{-1} res(q, q_dot, 0)``, :func:`dynamics.model.acceleration`, compiled, called
   from Python), on every scene of :mod:`benchmarks.speed_error`, for explicit and
   implicit methods and several tolerances; errors against the same converged references.
   At each error level, the fastest ``solve_ivp`` run within it against our cheapest
   configuration within it (env step 0.05 T0): the speedup at equal error.

2. **PyElastica** (the ``pyelastica`` package, the optional extra ``peers``; imported lazily:
   "not installed" is reported, not raised) on the scene it can do: the **cantilever** (the
   sleeve locked) with a **tilted dead load** at the tip, ``P (-cos alpha, sin alpha)``,
   ``P = 2 B/lbar^2``, ``alpha = 20 deg``, length ``lbar``, clamped at the origin along
   ``e_x``:

   - the static tip position against the closed-form elastica (:mod:`dynamics.equilibrium`
     with a very stiff spring, ``q = 1e8``, cross-checked against a direct shooting
     solution of ``theta'' = -P sin(theta + alpha)``, ``theta(0) = 0``, ``theta'(1) = 0``);
   - the fundamental frequency against the exact clamped-free value
     ``omega_1^2 = beta^4 B / (gamma L^4)``, ``beta L = 1.8751...`` (at zero load);

   each as a function of wall time. PyElastica reaches a static state by damped dynamics (it
   has no static solver): the load is ramped over 1 T0 by ``EndpointForces`` with
   ``AnalyticalLinearDamper`` (uniform damping ``2 omega_1`` of the loaded cantilever,
   critical for its slowest mode) and ``PositionVerlet``, 8 T0 in all, the rod clamped by
   ``OneEndFixedBC``. Its frequency
   comes from a least-squares fit of the free tip vibration started with the first
   clamped-free mode as velocity field. Its rod is a Cosserat rod: extensible, shearable,
   with rotary inertia (radius ``r``; ``rho A = gamma = 1``, ``E I = B = 1``), so it
   converges to the Euler-Bernoulli elastica only as ``r -> 0``, and its explicit step is
   bounded by ``min(0.2 dl r, 0.5 r^2)`` (measured: the axial and shear waves): the cost
   grows like ``n / min(dl r, r^2)``. The clamp of ``OneEndFixedBC`` holds the first
   element's directors, so the clamped section is that element's centre: we start the rod
   at ``-dl/2`` (length ``1 + dl/2``) so that it lies at the origin (without the shift the
   tip error is first order in ``dl``, 4.7e-2 at 20 elements).

   Our model runs the same scene in its **locked-sleeve limit**: the model has no
   locked-exit option, so the spring is made very stiff (``q = 1e8``, ``k lbar^3/B = 1.7e9``;
   the exit then moves by ``P cos(alpha)/k ~ 1e-9 lbar``), ``N`` modes: its static solve
   (Newton), its damped dynamics with the env integrator (the same protocol as PyElastica's:
   ramp over 1 T0, damping ``c = 2 omega_1``, 8 T0), its linearization, and the same
   free-vibration fit.

Timings on a shared machine are noisy: ratios measured in one run, best of repeats.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import time

import numpy as np

from benchmarks import speed_error as bse
from dynamics import integrators as ig
from dynamics import model as m

__all__ = [
    "BETA1",
    "CANTILEVER",
    "cantilever_peers",
    "cantilever_reference",
    "equal_error",
    "ivp_peers",
    "main",
    "ours_frequency",
    "ours_static",
    "print_report",
    "pyelastica_available",
    "pyelastica_frequency",
    "pyelastica_static",
    "run_all",
    "solve_ivp_equal_error",
]

#: The cantilever scene: tip load magnitude [B/lbar^2], tilt [rad], length [lbar].
CANTILEVER = {"P": 2.0, "alpha": math.radians(20.0), "length": 1.0}
#: ``beta_1 L`` of the clamped-free beam (root of ``1 + cos(b) cosh(b) = 0``).
BETA1 = 1.8751040687119611
#: The stiff spring of our locked-sleeve limit.
Q_LOCKED = 1e8
#: The settling protocol (both tools): load ramp [T0], total time [T0], and the uniform
#: (mass-proportional) damping [1/T0], twice the lowest angular frequency of the loaded
#: cantilever (2.843 rad/T0 by the oracle's vibration method at q = 1e8): critical damping of
#: the slowest mode, whose residual after 7 T0 is ~(1 + w t) exp(-w t) ~ 5e-8 of the deflection.
PE_RAMP, PE_T_END = 1.0, 8.0
OMEGA1_LOADED = 2.842994852078156
PE_DAMPING = 2.0 * OMEGA1_LOADED
#: Free vibration: initial velocity amplitude [lbar/T0] and recorded time [T0] (3 periods).
FREE_AMPLITUDE = 1e-4
FREE_TIME = 3.0 * 2.0 * math.pi / BETA1**2


def pyelastica_available() -> bool:
    return importlib.util.find_spec("elastica") is not None


def _pyelastica_version() -> str | None:
    if not pyelastica_available():
        return None
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pyelastica")
    except PackageNotFoundError:  # pragma: no cover - importable, but not installed as such
        return "unknown"


# ============================================================================ solve_ivp
def ivp_peers(quick: bool = False, refs=None, scenes=None, progress=None) -> dict:
    """Plain ``solve_ivp`` on every scene (:func:`benchmarks.speed_error.run_ivp`), errors
    against the converged references ``refs`` (computed if not given). For each scene and
    method, tolerances from loose to tight; a method stops after its first run over the
    budget. Returns ``{"rows": [...], "budget_s": ...}``."""
    say = progress or (lambda msg: None)
    if quick:
        plan, budget = [(3, ("DOP853",), (1e-3,))], 4.0
    else:
        plan, budget = (
            [
                (3, ("RK45", "DOP853", "LSODA", "Radau"), (1e-3, 1e-5)),
                (6, ("DOP853", "LSODA"), (1e-5, 1e-7)),
            ],
            30.0,
        )
    rows = []
    for name in scenes or bse.SCENES:
        sc = bse.SCENES[name]
        ref = refs[name] if refs and name in refs else bse.converged_reference(sc)
        for N, methods, rtols in plan:
            for method in methods:
                for rtol in rtols:
                    say(f"[peers] solve_ivp {name} N={N} {method} rtol={rtol:g}")
                    r = bse.run_ivp(sc, N, method, rtol, budget_s=budget, label="solve_ivp")
                    rows.append(bse._row(r, bse.compare(r, ref, sc)))
                    if r.over_budget:
                        break
    methods = sorted({x for _, ms, _ in plan for x in ms})
    rtols = sorted({x for _, _, rs in plan for x in rs}, reverse=True)
    modes = [N for N, _, _ in plan]
    return {
        "rows": rows,
        "budget_s": budget,
        "methods": list(methods),
        "rtols": list(rtols),
        "modes": list(modes),
    }


def equal_error(
    ours_rows, peer_rows, levels=bse.TOLERANCE_LEVELS, cost_key="wall_s", error_key=None
) -> list:
    """For each error level: the cheapest of ours and of the peer's runs within it, and the
    ratio of their costs (peer / ours). A peer that reaches no level within its budget gives
    a lower bound from its slowest abandoned run (``ratio_is_lower_bound``)."""

    def err(r):
        e = r["errors"]["tip"] if error_key is None else r[error_key]
        return math.inf if e is None else e

    out = []
    for lev in levels:
        ours = [r for r in ours_rows if err(r) <= lev]
        peer = [r for r in peer_rows if err(r) <= lev and not r.get("over_budget")]
        best_o = min(ours, key=lambda r: r[cost_key]) if ours else None
        best_p = min(peer, key=lambda r: r[cost_key]) if peer else None
        row = {
            "level": lev,
            "ours": None
            if best_o is None
            else {"label": best_o["label"], "cost": best_o[cost_key], "error": err(best_o)},
            "peer": None
            if best_p is None
            else {"label": best_p["label"], "cost": best_p[cost_key], "error": err(best_p)},
        }
        if best_o is not None and best_p is not None:
            row["ratio"] = best_p[cost_key] / best_o[cost_key]
            row["ratio_is_lower_bound"] = False
        elif best_o is not None:
            over = [r for r in peer_rows if r.get("over_budget")]
            if over:
                row["ratio"] = max(r[cost_key] for r in over) / best_o[cost_key]
                row["ratio_is_lower_bound"] = True
        out.append(row)
    return out


def _scene_cost_rows(rows, scene):
    """Our rows of one scene at the env step, with ``wall_scene_s`` the wall time of the
    whole run (to the end of the scene or to its event)."""
    out = []
    for r in rows:
        if r["scene"] != scene or r["over_budget"] or not r["success"] or r["dt"] != bse.ENV_DT:
            continue
        if r["model"] not in ("modal", "quasistatic"):
            continue
        out.append(dict(r, wall_scene_s=r["wall_s"]))
    return out


def solve_ivp_equal_error(ivp_rows, speed_rows, scenes=None) -> dict:
    """Per scene, :func:`equal_error` of our runs (``speed_rows``, env step 0.05) against the
    ``solve_ivp`` runs, both costed by the wall time of the whole scene."""
    out = {}
    for name in scenes or bse.SCENES:
        ours = _scene_cost_rows(speed_rows, name)
        peer = [dict(r, wall_scene_s=r["wall_s"]) for r in ivp_rows if r["scene"] == name]
        out[name] = equal_error(ours, peer, cost_key="wall_scene_s") if ours else []
    return out


# ============================================================================ cantilever
def cantilever_reference() -> dict:
    """The static tip of the cantilever under the tilted dead load: the closed form of
    :mod:`dynamics.equilibrium` at ``q = 1e8`` (a very stiff spring), and a direct shooting
    solution of the clamped elastica (scipy, rtol 1e-13) as its check."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    from dynamics import equilibrium as eqm
    from dynamics.params import spring_stiffness_from_q

    P, a = CANTILEVER["P"], CANTILEVER["alpha"]
    k_hat = spring_stiffness_from_q(Q_LOCKED)
    res = eqm.equilibria(Q_LOCKED, a, P / k_hat, 0.5, stability=False)
    eq = min((e for e in res.equilibria if e.theta_l > 0.0), key=lambda e: e.theta_l)
    closed = np.array([1.0 + eq.u1, eq.u2])

    def f(s, y):  # theta'' = -P sin(theta + alpha), x' = cos theta, y' = sin theta
        return [y[1], -P * math.sin(y[0] + a), math.cos(y[0]), math.sin(y[0])]

    def shoot(k0, full=False):
        sol = solve_ivp(f, (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-13, atol=1e-14, method="DOP853")
        return sol.y[:, -1] if full else sol.y[1, -1]

    k0 = brentq(shoot, 0.0, 4.0 * P, xtol=1e-15)
    y = shoot(k0, full=True)
    shot = np.array([y[2], y[3]])
    return {
        "tip": closed.tolist(),
        "tip_shooting": shot.tolist(),
        "closed_vs_shooting": float(np.hypot(*(closed - shot))),
        "theta_tip": float(eq.theta_l),
        "l_eq": float(eq.l_eq),
        "omega2_exact": BETA1**4,
        "omega2_exact_Omega2": BETA1**4 / m.OMEGA_UNIT**2,
    }


def _pe_rod(n, r):
    """A PyElastica rod of ``n`` elements and radius ``r`` with ``rho A = 1``, ``E I = 1``,
    the clamped section (first element's centre) at the origin, along ``e_x``."""
    import elastica as ea

    area = math.pi * r * r
    second_moment = math.pi * r**4 / 4.0
    dl = 1.0 / (n - 0.5)
    rod = ea.CosseratRod.straight_rod(
        n,
        np.array([-0.5 * dl, 0.0, 0.0]),
        np.array([1.0, 0, 0]),
        np.array([0.0, 0.0, 1.0]),
        1.0 + 0.5 * dl,
        r,
        1.0 / area,
        youngs_modulus=1.0 / second_moment,
    )
    return rod, dl


def pe_time_step(n, r) -> float:
    """PyElastica's time step: 0.8 of the largest stable one found by trial,
    ``min(0.2 dl r, 0.5 r^2)`` (``dl`` the element length)."""
    dl = 1.0 / (n - 0.5)
    return 0.8 * min(0.2 * dl * r, 0.5 * r * r)


def _pe_static_sim(n, r):
    """The PyElastica simulator of the loaded cantilever: ``(sim, rod, dt, stepper)``."""
    import elastica as ea

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    P, a = CANTILEVER["P"], CANTILEVER["alpha"]
    sim = Sim()
    rod, _dl = _pe_rod(n, r)
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    F = P * np.array([-math.cos(a), math.sin(a), 0.0])
    sim.add_forcing_to(rod).using(ea.EndpointForces, 0.0 * F, F, ramp_up_time=PE_RAMP)
    dt = pe_time_step(n, r)
    sim.dampen(rod).using(
        ea.AnalyticalLinearDamper, uniform_damping_constant=PE_DAMPING, time_step=dt
    )
    sim.finalize()
    return sim, rod, dt, ea.PositionVerlet()


def pyelastica_static(n, r, ref_tip, memory=True) -> dict:
    """PyElastica's static tip by damped dynamics (module docstring); error, wall time, and
    the peak traced memory of building the simulator and 200 steps (a separate run)."""
    t_setup = time.perf_counter()
    sim, rod, dt, stepper = _pe_static_sim(n, r)
    steps = math.ceil(PE_T_END / dt)
    t0 = time.perf_counter()
    t = 0.0
    for _ in range(steps):
        t = stepper.step(sim, t, dt)
    wall = time.perf_counter() - t0
    tip = rod.position_collection[:2, -1].copy()
    err = float(np.hypot(*(tip - ref_tip))) if np.all(np.isfinite(tip)) else math.inf
    peak = None
    if memory:

        def short():
            s_, _, dt_, st_ = _pe_static_sim(n, r)
            tt = 0.0
            for _ in range(200):
                tt = st_.step(s_, tt, dt_)

        peak = bse.peak_bytes(short)
    return {
        "tool": "pyelastica",
        "route": "damped dynamics",
        "n_elements": n,
        "radius": r,
        "dt": dt,
        "steps": steps,
        "wall_s": wall,
        "setup_s": t0 - t_setup,
        "us_per_step": wall / steps * 1e6,
        "error": err,
        "peak_bytes": peak,
        "label": f"PyElastica n={n}, r={r:g}, dt={dt:.2g}",
    }


def _clamped_free_mode(x):
    """First clamped-free mode shape ``phi_1(x)`` and slope, normalized ``phi_1(1) = 1``."""
    b = BETA1
    s = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    w = np.cosh(b * x) - np.cos(b * x) - s * (np.sinh(b * x) - np.sin(b * x))
    dw = b * (np.sinh(b * x) + np.sin(b * x) - s * (np.cosh(b * x) - np.cos(b * x)))
    w1 = math.cosh(b) - math.cos(b) - s * (math.sinh(b) - math.sin(b))
    return w / w1, dw / w1


def _fit_omega(t, y):
    """Angular frequency of ``y(t) ~ A sin(w t) + B cos(w t) + C`` by least squares in ``w``
    (started from the zero-crossing estimate)."""
    from scipy.optimize import minimize_scalar

    y = np.asarray(y) - np.mean(y)
    s = np.signbit(y)
    cross = np.nonzero(s[1:] != s[:-1])[0]
    tc = t[cross] - y[cross] * (t[cross + 1] - t[cross]) / (y[cross + 1] - y[cross])
    w0 = math.pi / np.mean(np.diff(tc)) if tc.size >= 3 else BETA1**2

    def resid(w):
        A = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
        c, _res, *_ = np.linalg.lstsq(A, y, rcond=None)
        return float(np.sum((A @ c - y) ** 2))

    r = minimize_scalar(resid, bracket=(0.99 * w0, w0, 1.01 * w0), tol=1e-12)
    return float(r.x)


def pyelastica_frequency(n, r) -> dict:
    """PyElastica's fundamental frequency from the free tip vibration (module docstring)."""
    import elastica as ea

    class Sim(ea.BaseSystemCollection, ea.Constraints):
        pass

    t_setup = time.perf_counter()
    sim = Sim()
    rod, _dl = _pe_rod(n, r)
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    sim.finalize()
    x_nodes = rod.position_collection[0].copy()
    x_elem = 0.5 * (x_nodes[1:] + x_nodes[:-1])
    w, _ = _clamped_free_mode(np.clip(x_nodes, 0.0, None))
    _, dw = _clamped_free_mode(np.clip(x_elem, 0.0, None))
    rod.velocity_collection[1, :] = FREE_AMPLITUDE * w
    rod.omega_collection[0, :] = FREE_AMPLITUDE * dw  # d1 = e_z: the bending rotation rate
    rod.velocity_collection[1, 0] = 0.0
    rod.omega_collection[0, 0] = 0.0
    dt = pe_time_step(n, r)
    steps = math.ceil(FREE_TIME / dt)
    every = max(1, steps // 3000)
    ts, ys = [], []
    stepper = ea.PositionVerlet()
    t = 0.0
    t0 = time.perf_counter()
    for i in range(steps):
        t = stepper.step(sim, t, dt)
        if (i + 1) % every == 0:
            ts.append(t)
            ys.append(rod.position_collection[1, -1])
    wall = time.perf_counter() - t0
    omega = _fit_omega(np.array(ts), np.array(ys))
    err = abs(omega**2 - BETA1**4) / BETA1**4
    return {
        "tool": "pyelastica",
        "route": "free vibration",
        "n_elements": n,
        "radius": r,
        "dt": dt,
        "steps": steps,
        "wall_s": wall,
        "setup_s": t0 - t_setup,
        "us_per_step": wall / steps * 1e6,
        "omega2": omega**2,
        "error": float(err),
        "label": f"PyElastica n={n}, r={r:g}",
    }


def _best_of(fn, reps, budget_s=0.5):
    best, spent, out = math.inf, 0.0, None
    for _ in range(max(1, reps)):
        t0 = time.perf_counter()
        out = fn()
        w = time.perf_counter() - t0
        best, spent = min(best, w), spent + w
        if spent > budget_s:
            break
    return best, out


def ours_static(N, ref_tip, reps=5) -> list:
    """Our model at ``q = 1e8`` (locked sleeve): the static solve (Newton with continuation
    in the load from the unloaded rod, 20 steps) and the damped dynamics with the env
    integrator (PyElastica's protocol; defaults ``sigma = 0.3``, dt = 0.05); tip errors
    against the closed form, best wall times."""
    P, a = CANTILEVER["P"], CANTILEVER["alpha"]
    model = m.make_model(N)
    params = m.make_params(Q_LOCKED, 0.5, 0.0)
    p = P / params[0]
    wall, res = _best_of(lambda: m.solve_static(model, params, p, a, continuation_steps=20), reps)
    tip = np.array([1.0 + res.u1, res.u2])
    peak = bse.peak_bytes(
        lambda: m.solve_static(m.make_model(N), params, p, a, continuation_steps=20)
    )
    rows = [
        {
            "tool": "ours",
            "route": "static solve",
            "n_modes": N,
            "wall_s": wall,
            "peak_bytes": peak,
            "error": float(np.hypot(*(tip - ref_tip))) if res.success else math.inf,
            "label": f"ours N={N}, static Newton",
        }
    ]
    dt = 0.05
    K = round(PE_T_END / dt)
    t = np.arange(K + 1) * dt
    pl = p * np.minimum(t / PE_RAMP, 1.0)
    ctl = np.ascontiguousarray(np.column_stack([pl[:-1], pl[1:], np.full(K, a), np.full(K, a)]))
    prm = m.make_params(Q_LOCKED, 0.5, PE_DAMPING)
    work = m.make_work(model)
    n2 = m.state_size(N)
    states = np.zeros((K + 1, n2))
    info = np.zeros(3)
    ig.rollout(np.zeros(n2), ctl[:2], prm, dt, model, work, states[:3], info)
    st = [0]

    def go():
        y = np.zeros(n2)
        st[0] = ig.rollout(y, ctl, prm, dt, model, work, states, info)[0]
        return y

    wall, y = _best_of(go, reps)
    buf = np.empty(2)
    m.tip_position(y, model, work, buf)
    rows.append(
        {
            "tool": "ours",
            "route": "damped dynamics",
            "n_modes": N,
            "wall_s": wall,
            "error": float(np.hypot(*(buf - ref_tip))) if st[0] == 0 else math.inf,
            "steps": K,
            "label": f"ours N={N}, env integrator, {K} steps",
        }
    )
    return rows


def ours_frequency(N, reps=5) -> list:
    """Our model at ``q = 1e8``, zero load: the lowest bending ``omega^2`` of the
    linearization, and of the free vibration fitted as PyElastica's; relative errors
    against ``beta^4``."""
    model = m.make_model(N)
    params = m.make_params(Q_LOCKED, 0.5, 0.0)
    state = np.zeros(m.state_size(N))
    wall, lin = _best_of(lambda: m.linearize(model, state, params, 0.0, 0.0), reps)
    w2 = lin.omega2 * m.OMEGA_UNIT**2
    bend = float(w2[np.argmin(np.abs(w2 - BETA1**4))])  # the axial mode is at k/(1 + lhat)
    rows = [
        {
            "tool": "ours",
            "route": "linearization",
            "n_modes": N,
            "wall_s": wall,
            "omega2": bend,
            "error": abs(bend - BETA1**4) / BETA1**4,
            "label": f"ours N={N}, linearize",
        }
    ]
    # free vibration: initial velocity = the clamped-free mode's rotation rate
    a_dot = m.project_rotation(model, lambda xi: FREE_AMPLITUDE * _clamped_free_mode(xi)[1])
    dt = 0.05
    K = math.ceil(FREE_TIME / dt)
    y0 = np.zeros(m.state_size(N))
    y0[N + 2 :] = a_dot
    ctl = np.zeros((K, 4))
    work = m.make_work(model)
    states = np.zeros((K + 1, y0.size))
    info = np.zeros(3)
    ig.rollout(y0.copy(), ctl[:2], params, dt, model, work, states[:3], info)
    wall, _ = _best_of(
        lambda: ig.rollout(y0.copy(), ctl, params, dt, model, work, states, info), reps
    )
    tips = bse.tip_positions(model, states)
    omega = _fit_omega(np.arange(K + 1) * dt, tips[:, 1])
    rows.append(
        {
            "tool": "ours",
            "route": "free vibration",
            "n_modes": N,
            "wall_s": wall,
            "omega2": omega**2,
            "error": abs(omega**2 - BETA1**4) / BETA1**4,
            "steps": K,
            "label": f"ours N={N}, env integrator, {K} steps",
        }
    )
    return rows


def cantilever_peers(quick: bool = False, progress=None) -> dict:
    """The cantilever comparison (module docstring): rows for PyElastica and ours, and the
    speedups at equal error."""
    say = progress or (lambda msg: None)
    ref = cantilever_reference()
    out = {
        "reference": ref,
        "pyelastica_version": _pyelastica_version(),
        "static": [],
        "frequency": [],
    }
    modes = (2, 3, 4, 6) if quick else (2, 3, 4, 5, 6, 8, 12)
    for N in modes:
        out["static"].extend(ours_static(N, np.array(ref["tip"])))
        out["frequency"].extend(ours_frequency(N))
    if not pyelastica_available():
        out["pyelastica"] = "not installed (pip install 'rodsleeve[peers]')"
    else:
        out["pyelastica"] = "installed"
        static_cfg = (
            ((20, 0.02),)
            if quick
            else ((10, 0.04), (20, 0.04), (20, 0.02), (40, 0.02), (40, 0.01), (80, 0.01))
        )
        freq_cfg = (
            ((20, 0.02),) if quick else ((10, 0.04), (20, 0.02), (40, 0.02), (40, 0.01), (80, 0.01))
        )
        say("[peers] PyElastica: compile / load its numba cache")
        pyelastica_static(10, 0.05, np.array(ref["tip"]), memory=False)  # warm-up: numba
        for n, r in static_cfg:
            say(f"[peers] PyElastica static n={n} r={r:g}")
            out["static"].append(pyelastica_static(n, r, np.array(ref["tip"])))
        for n, r in freq_cfg:
            say(f"[peers] PyElastica frequency n={n} r={r:g}")
            out["frequency"].append(pyelastica_frequency(n, r))
    levels = (1e-2, 1e-3, 1e-4, 1e-5)
    for key in ("static", "frequency"):
        rows = out[key]
        mine = [dict(r, errors={"tip": r["error"]}) for r in rows if r["tool"] == "ours"]
        theirs = [dict(r, errors={"tip": r["error"]}) for r in rows if r["tool"] != "ours"]
        out[f"{key}_equal_error"] = equal_error(mine, theirs, levels)
        mine_dyn = [r for r in mine if r["route"] in ("damped dynamics", "free vibration")]
        out[f"{key}_equal_error_same_route"] = equal_error(mine_dyn, theirs, levels)
    return out


# ============================================================================ all
def run_all(quick: bool = False, refs=None, speed_rows=None, progress=None) -> dict:
    """Both comparisons. ``refs``: converged references by scene (from
    :func:`benchmarks.speed_error.run_all` with ``keep_references``); ``speed_rows``: its
    rows (our configurations), for the speedups at equal error against ``solve_ivp``."""
    t0 = time.perf_counter()
    if refs is None:
        refs = {n: bse.converged_reference(s) for n, s in bse.SCENES.items()}
    ivp = ivp_peers(quick, refs, progress=progress)
    if speed_rows is None:
        speed_rows = []
        for name, sc in bse.SCENES.items():
            for N in (3, 4, 6):
                r = bse.run_modal(sc, N)
                speed_rows.append(bse._row(r, bse.compare(r, refs[name], sc)))
    ivp["equal_error"] = solve_ivp_equal_error(ivp["rows"], speed_rows)
    cant = cantilever_peers(quick, progress=progress)
    return {
        "quick": bool(quick),
        "solve_ivp": ivp,
        "cantilever": cant,
        "machine": bse.machine_info(),
        "wall_s": time.perf_counter() - t0,
    }


def _ratio(row):
    if row.get("ratio") is None:
        return "-"
    return (">" if row.get("ratio_is_lower_bound") else "") + f"{row['ratio']:,.0f}x"


def print_report(out: dict) -> None:
    ivp = out["solve_ivp"]
    print(
        f"Peers ({'quick' if out['quick'] else 'full'} run, load average "
        f"{out['machine']['load_average']})"
    )
    print(f"\n== plain solve_ivp on the same equations (budget {ivp['budget_s']:g} s per run)")
    for r in ivp["rows"]:
        e = r["errors"]
        cost = f">{r['wall_s']:.1f} s (abandoned)" if r["over_budget"] else f"{r['wall_s']:.2f} s"
        print(
            f"   {r['scene']:15s} {r['label']:38s} tip {bse._fmt(e['tip'])}  {cost}"
            f"  nfev {r['nfev']}"
        )
    print("   at equal tip error (ours: cheapest configuration at dt = 0.05 within the level):")
    for name, rows in ivp["equal_error"].items():
        print(f"   {name:15s} " + "; ".join(f"{r['level']:g}: {_ratio(r)}" for r in rows))
    c = out["cantilever"]
    ref = c["reference"]
    print(
        f"\n== cantilever, tilted dead load P = {CANTILEVER['P']:g}, alpha = 20 deg "
        f"(PyElastica {c['pyelastica_version'] or 'not installed'})"
    )
    print(
        f"   closed-form tip ({ref['tip'][0]:.10f}, {ref['tip'][1]:.10f}); against shooting "
        f"{ref['closed_vs_shooting']:.1e}; omega_1^2 exact beta^4 = {ref['omega2_exact']:.8f}"
    )
    for key, what in (
        ("static", "static tip error [lbar]"),
        ("frequency", "omega_1^2 relative error"),
    ):
        print(f"   {what}:")
        for r in c[key]:
            print(
                f"     {r['label']:40s} {r['route']:16s} {bse._fmt(r['error'], '.2e'):>9s}  "
                f"{r['wall_s'] * 1e3:10.3f} ms"
            )
        print(
            "   at equal error (any route of ours / the same route): "
            + "; ".join(
                f"{a['level']:g}: {_ratio(a)} / {_ratio(b)}"
                for a, b in zip(c[f"{key}_equal_error"], c[f"{key}_equal_error_same_route"])
            )
        )
    print(f"\n(peers wall time {out['wall_s']:.1f} s)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.peers", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    out = run_all(quick=args.quick)
    if args.json:
        from benchmarks.common import json_default
        from dynamics.jsonio import dumps

        print(dumps(out, default=json_default))
    else:
        print_report(out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
