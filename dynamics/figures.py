"""The paper's theory figures, regenerated from the oracle (matplotlib, Agg backend).

``paper_figures(out_dir)`` writes one small PNG per figure of Bosi et al. (2016):

- ``fig2_deformed_shapes.png``: deformed shapes and tip trajectory along the loading, q = 0.3
  and q = 1.2, perfect (alpha = 0) and imperfect (alpha = 26.78 deg) (paper Fig. 2);
- ``fig3_prototype_path.png``: the q = 0.52, alpha = 12 deg path with the five loads of the
  prototype experiment, P = 0, 24, 44, 64, 84 N (paper Fig. 3);
- ``fig4_paths_q0.3.png``, ``fig4_paths_q0.7.png``: theta_l-p roots of the cubic (stable solid,
  unstable dashed) and the loading paths in u1 and u2, three tilts each (paper Fig. 4);
- ``fig5_restabilization_map.png``: the region with alpha_max(q), the paper's fit and the
  inset of the largest deflection (paper Fig. 5);
- ``fig6_det_h.png``: sign(h) ln(1 + |h|) against omega^2/Omega^2 at the two example states
  (paper Fig. 6);
- ``fig8_q0.45_paths.png``: q = 0.45 paths for alpha = 9 and 20 deg, deflection and insertion
  (paper Fig. 8).

Every curve is computed, none is digitized from the paper. Paths are drawn stable solid,
unstable dashed, and a snap (a dynamic jump at constant load) as a dotted arrow with its own
legend entry, never as a line of equilibria; Fig. 4's roots run through both folds (the
oracle's, :func:`fold_thetas`), where the low and high roots meet.
"""

from __future__ import annotations

import math
import os

import numpy as np

from .params import RodSleeveParameters

__all__ = ["paper_figures", "plot_path", "plot_equilibria", "plot_map", "draw_rod",
           "branch_curves_through_folds", "fold_thetas"]

STABLE_STYLE = dict(ls="-", lw=1.6)
UNSTABLE_STYLE = dict(ls="--", lw=1.0)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _split_by_stability(x, y, stable):
    """Two copies of ``y``: stable points only and unstable points only (joined at changes)."""
    stable = np.asarray(stable, dtype=bool)
    ys = np.where(stable, y, np.nan)
    yu = np.where(~stable, y, np.nan)
    change = np.flatnonzero(stable[1:] != stable[:-1])
    for i in change:  # join the two styles at the change
        ys[i + 1] = y[i + 1] if stable[i] else ys[i + 1]
        yu[i + 1] = y[i + 1] if not stable[i] else yu[i + 1]
        ys[i] = y[i] if stable[i + 1] else ys[i]
        yu[i] = y[i] if not stable[i + 1] else yu[i]
    return ys, yu


SNAP_STYLE = dict(ls=":", lw=1.0)
SNAP_LABEL = "snap: jump at constant load (not equilibria)"


def _snap_jumps(path):
    """``(i, i + 1)`` for each snap of ``path`` that lands on a later point of it: the two
    points are the states before and after a dynamic jump at one load, not joined by
    equilibria (a snap that ejects the rod ends the path)."""
    n = len(path.p)
    return [(e.index, e.index + 1) for e in path.events
            if e.kind == "snap" and 0 <= e.index < n - 1]


def _plot_path_curve(ax, path, x, y, color, *, stable=None, label=None, stable_style=None,
                     unstable_style=None, unstable_color=None):
    """Draw one loading path ``(x, y)``: stable solid, unstable dashed, and each snap as a
    dotted arrow from the state before the jump to the state after it, never as a line of
    equilibria. ``x``, ``y`` may be a leading part of the path (its first ``len(x)`` points):
    the snaps past it are left out. Returns whether a snap was drawn."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if stable is None:
        stable = path.stable if path.stable is not None else np.ones(len(x), dtype=bool)
    stable = np.asarray(stable, dtype=bool)[:len(x)]
    jumps = [(i, j) for i, j in _snap_jumps(path) if j < len(x)]
    cuts = [0] + [j for _, j in jumps] + [len(x)]
    first = True
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b <= a:
            continue
        ys, yu = _split_by_stability(x[a:b], y[a:b], stable[a:b])
        ax.plot(x[a:b], ys, color=color, **(stable_style or STABLE_STYLE),
                label=label if first else None)
        ax.plot(x[a:b], yu, color=unstable_color or color, **(unstable_style or UNSTABLE_STYLE))
        first = False
    for i, j in jumps:
        ax.annotate("", xy=(x[j], y[j]), xytext=(x[i], y[i]),
                    arrowprops=dict(arrowstyle="->", color=color, shrinkA=0, shrinkB=0,
                                    **SNAP_STYLE))
    return bool(jumps)


def _snap_legend_entry(ax, color="0.3"):
    """A legend entry for the snap style (an empty line: the arrows carry no label)."""
    ax.plot([], [], color=color, **SNAP_STYLE, label=SNAP_LABEL)


def _to_drawing(alpha, x, y):
    """Sleeve-frame points to a drawing frame in which the dead load points straight down."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    return x * sa + y * ca, x * ca - y * sa


def draw_rod(ax, eq, color="C0", lw=1.5, sleeve=True, alpha_line=1.0):
    """Draw the deformed rod of an :class:`~dynamics.equilibrium.Equilibrium` (and the sleeve)."""
    from .equilibrium import shape

    s = np.linspace(-eq.lhat, 1.0, 160)
    th, x, y = shape(eq, s)
    X, Y = _to_drawing(eq.alpha, x, y)
    ax.plot(X, Y, color=color, lw=lw, alpha=alpha_line)
    if sleeve:
        xs = np.array([-eq.lhat - 0.2, 0.0])
        for off in (-0.03, 0.03):
            SX, SY = _to_drawing(eq.alpha, xs, np.full(2, off))
            ax.plot(SX, SY, color="0.35", lw=2.0)
    return X[-1], Y[-1]


# --------------------------------------------------------------------------- single plots
def plot_path(path, filename):
    """The loading path: p against u2 and u1 (stable solid, unstable dashed), with events."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), sharey=True)
    for ax, u, name in ((axes[0], path.u2, "u2"), (axes[1], path.u1, "u1")):
        snapped = _plot_path_curve(ax, path, u, path.p, "C0", unstable_color="C3")
        if snapped:
            _snap_legend_entry(ax, "C0")
            ax.legend(fontsize=7, loc="best")
        for e in path.events:
            ax.plot(u[e.index], path.p[e.index], "ko", ms=4)
            ax.annotate(e.kind, (u[e.index], path.p[e.index]), fontsize=7,
                        xytext=(4, -10), textcoords="offset points")
        ax.set_xlabel(f"{name}(lbar)/lbar")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("p = P/(k lbar)")
    fig.suptitle(f"loading path, q = {path.q:g}, alpha = {math.degrees(path.alpha):.4g} deg: "
                 f"{'restabilizes' if path.restabilizes else 'no restabilization'}", fontsize=9)
    fig.tight_layout()
    fig.savefig(filename, dpi=90)
    plt.close(fig)
    return filename


def plot_equilibria(res, filename):
    """The shapes of every equilibrium at one load (stable solid, unstable dashed)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    for i, eq in enumerate(res):
        style = "-" if eq.stable in (True, None) else "--"
        from .equilibrium import shape

        s = np.linspace(-eq.lhat, 1.0, 160)
        th, x, y = shape(eq, s)
        X, Y = _to_drawing(eq.alpha, x, y)
        ax.plot(X, Y, style, color=f"C{i}", label=f"theta_l = {eq.theta_l:.3f}"
                + ("" if eq.stable is None else (" stable" if eq.stable else " unstable")))
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    ax.set_title(f"q = {res.q:g}, alpha = {math.degrees(res.alpha):.3g} deg, p = {res.p:g}",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(filename, dpi=90)
    plt.close(fig)
    return filename


def _region_label_spot(m, ok):
    """Where to write "restabilization": the paper's spot (q 0.15, 10 deg) if it lies in the
    shaded region of this grid, else the middle of the region's q span at a third of
    ``alpha_max`` there; None when no grid point restabilizes."""
    if not np.any(m.restabilizes):
        return None
    qs = m.q[np.any(m.restabilizes, axis=1)]
    if qs.min() <= 0.15 <= qs.max():
        i = int(np.argmin(np.abs(m.q - 0.15)))
        if ok[i] and m.alpha.min() <= math.radians(10.0) < min(m.alpha_max[i], m.alpha.max()):
            return 0.15, 10.0, "left", "baseline"
    q_mid = 0.5 * (qs.min() + qs.max())
    i = int(np.argmin(np.abs(m.q - q_mid)))
    a_top = math.degrees(m.alpha_max[i]) if ok[i] else math.degrees(m.alpha.max())
    a_lo = math.degrees(m.alpha.min())
    return q_mid, a_lo + (min(a_top, math.degrees(m.alpha.max())) - a_lo) / 3.0, "center", "center"


def plot_map(m, filename):
    """The restabilization region (paper Fig. 5) with the inset of the largest deflection.

    Each element is drawn only where it applies to the grid: the shading and its label where
    some point restabilizes, ``alpha_max(q)`` and the paper's fit over the grid's ``q < 1``,
    the inset where the largest deflection is known; a grid without restabilization says so.
    """
    from .equilibrium import alpha_max_fit

    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.2, 4.2))
    a_deg = np.degrees(m.alpha)
    any_restab = bool(np.any(m.restabilizes))
    if any_restab:
        ax.contourf(m.q, a_deg, m.restabilizes.T.astype(float), levels=[0.5, 1.5],
                    colors=["#cfe3f7"])
    ok = (m.q < 1.0) & np.isfinite(m.alpha_max)
    if np.any(ok):
        ax.plot(m.q[ok], np.degrees(m.alpha_max[ok]), "r-", lw=1.8, label="alpha_max(q)")
        q_lo, q_hi = max(float(m.q.min()), 1e-3), min(float(m.q.max()), 1.0)
        if q_lo < q_hi:
            qq = np.linspace(q_lo, q_hi, 200)
            ax.plot(qq, np.degrees(alpha_max_fit(qq)), "b--", lw=1.0,
                    label="fit, paper Eq. (cerchio)")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("q")
    ax.set_ylabel("alpha [deg]")
    ax.set_xlim(float(m.q.min()), float(m.q.max()))
    ax.set_ylim(0, 90)
    spot = _region_label_spot(m, ok)
    if spot is not None:
        ax.text(spot[0], spot[1], "restabilization", fontsize=9, ha=spot[2], va=spot[3])
    else:
        ax.text(0.5, 0.5, "no restabilization on this grid", transform=ax.transAxes,
                ha="center", va="center", fontsize=9)
    known = ok & np.isfinite(m.max_deflection)
    if np.any(known):
        ins = ax.inset_axes([0.55, 0.35, 0.4, 0.3])
        ins.plot(m.q[known], m.max_deflection[known], "k-", lw=1.2)
        i = int(np.nanargmax(np.where(known, m.max_deflection, np.nan)))
        ins.plot(m.q[i], m.max_deflection[i], "ro", ms=3)
        top = float(m.max_deflection[i])
        ins.set_ylim(0.0, 1.4 * top if top > 0.0 else 1.0)
        # in the inset's own coordinates, above the curve: it cannot run off the inset
        ins.text(0.04, 0.95, f"{top:.3f} at q = {m.q[i]:.2f}", transform=ins.transAxes,
                 fontsize=6, ha="left", va="top")
        ins.set_xlabel("q", fontsize=7)
        ins.set_ylabel("max u2/lbar", fontsize=7)
        ins.tick_params(labelsize=6)
    fig.tight_layout()
    fig.savefig(filename, dpi=90)
    plt.close(fig)
    return filename


# --------------------------------------------------------------------------- paper figures
def _fig2(out, lhat):
    from .equilibrium import loading_path

    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(7, 7))
    snapped = False
    for row, q in enumerate((0.3, 1.2)):
        for col, a_deg in enumerate((0.0, 26.78)):
            ax = axes[row, col]
            path = loading_path(q, math.radians(a_deg), 300, lhat)
            loads = np.linspace(0.0, path.p[-1], 7)[1:]
            if not path.restabilizes:
                loads = np.linspace(0.0, path.p[-1], 6)[1:]
            for k, pk in enumerate(loads):
                i = int(np.searchsorted(path.p, pk, side="left"))
                i = min(i, len(path.p) - 1)
                eq = path.point(i)
                draw_rod(ax, eq, color=plt.cm.Blues(0.35 + 0.1 * k), sleeve=(k == 0))
                ax.annotate(f"p={path.p[i]:.2f}", _to_drawing(eq.alpha, 1 + eq.u1, eq.u2),
                            fontsize=6, xytext=(2, 2), textcoords="offset points")
            X, Y = _to_drawing(path.alpha, 1 + path.u1, path.u2)
            snapped |= _plot_path_curve(ax, path, X, Y, "r", stable=np.ones(len(X), bool),
                                        stable_style=dict(ls="--", lw=1.0))
            ax.set_aspect("equal")
            ax.set_xlim(-0.9, 1.3)
            ax.set_ylim(-1.2, 1.1)
            ax.set_title(f"q = {q}, alpha = {a_deg} deg", fontsize=9)
            ax.tick_params(labelsize=7)
    fig.suptitle("deformed shapes along monotonic loading (paper Fig. 2); tip trajectory dashed"
                 + ("; snaps dotted arrows" if snapped else ""),
                 fontsize=9)
    fig.tight_layout()
    name = os.path.join(out, "fig2_deformed_shapes.png")
    fig.savefig(name, dpi=80)
    plt.close(fig)
    return name


def prototype_experiment_loads():
    """The loads of the alpha = 12 deg experiment, P = 0, 24, 44, 64, 84 N, as ``p``."""
    proto = RodSleeveParameters.prototype(outside_length=0.47, tilt_deg=12.0)
    return proto, np.array([proto.p_from_force(P) for P in (0.0, 24.0, 44.0, 64.0, 84.0)])


def _fig3(out, lhat):
    from .equilibrium import loading_path

    plt = _plt()
    proto, p_exp = prototype_experiment_loads()
    path = loading_path(proto.q, proto.tilt, 600, lhat, stability=True)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(8, 3.8), gridspec_kw={"width_ratios": [1.3, 1]})
    if _plot_path_curve(ax, path, path.u2, path.p, "k", stable_style=dict(ls="-", lw=1.5)):
        _snap_legend_entry(ax, "k")
        ax.legend(fontsize=7)
    u2_exp = np.interp(p_exp, path.p, path.u2)
    ax.plot(u2_exp, p_exp, "o", color="red", ms=6, zorder=3)
    for lab, u, pp in zip("ABCDE", u2_exp, p_exp):
        ax.annotate(lab, (u, pp), xytext=(5, -3), textcoords="offset points", fontsize=8)
    ax.set_xlabel("u2(lbar)/lbar")
    ax.set_ylabel("p = P/(k lbar)")
    ax.set_title(f"q = {proto.q:.2f}, alpha = 12 deg (paper Fig. 3)", fontsize=9)
    ax.grid(alpha=0.3)
    for k, pk in enumerate(p_exp):
        i = min(int(np.searchsorted(path.p, pk)), len(path.p) - 1)
        eq = path.point(i)
        X, Y = _to_drawing(eq.alpha, *draw_shape_xy(eq))
        ax2.plot(X + 0.5 * k, Y, lw=1.5, color="C0")
        ax2.text(0.5 * k, -0.7, "ABCDE"[k], fontsize=8)
    ax2.set_aspect("equal")
    ax2.set_axis_off()
    fig.tight_layout()
    name = os.path.join(out, "fig3_prototype_path.png")
    fig.savefig(name, dpi=80)
    plt.close(fig)
    return name


def draw_shape_xy(eq):
    from .equilibrium import shape

    th, x, y = shape(eq, np.linspace(-min(eq.lhat, 0.6), 1.0, 120))
    return x, y


def fold_thetas(q, alpha):
    """The tip rotations at which the low and high roots of the cubic join (the discriminant,
    paper Eq. (discriminant), vanishes: ``c D^2 = 4 k_hat / 27``), located by the oracle's
    root finder: ``()`` without restabilization, else ``(near, far)`` around the gap in
    ``theta_l`` with no first-mode equilibrium (one value where they touch, at ``alpha_max``).
    The near one is the loading path's ``"fold"``."""
    from . import _closed_form as cf
    from .equilibrium import _fold_theta
    from .params import spring_stiffness_from_q

    k_hat = spring_stiffness_from_q(q)
    G, theta_argmax = cf.max_fold_function(alpha)
    target = 4.0 * k_hat / 27.0
    if not (alpha > 0.0 and G >= target):
        return ()
    near = float(_fold_theta(alpha, k_hat, theta_argmax))
    f_top = float(cf.fold_function(theta_argmax, alpha)) - target
    hi = 0.5 * math.pi - alpha  # c = 0 there: the fold function is zero
    if f_top <= 0.0:
        return (near,)
    far = float(cf.brent_root(1, theta_argmax, hi, f_top, float(cf.fold_function(hi, alpha))
                              - target, alpha, k_hat, 0.0, target, 0.0))
    return near, far


def branch_curves_through_folds(q, alpha, n_points, lhat):
    """:func:`dynamics.equilibrium.branch_curves` (with stability) with the fold states
    inserted (:func:`fold_thetas`), where ``p_low = p_high = 1/(3 c)``, so that the low and
    high roots are drawn joining where they join. A fold state takes the stability of its
    grid neighbour on each root (``omega^2 = 0`` at the fold itself), or ``nan`` out of the
    sleeve."""
    from . import _closed_form as cf
    from .equilibrium import BranchCurves, branch_curves
    from .params import spring_stiffness_from_q

    b = branch_curves(q, alpha, n_points, lhat, stability=True)
    k_hat = spring_stiffness_from_q(q)
    th, lo, hi = b.theta_l, b.p_low, b.p_high
    om_lo, om_hi = b.omega2_low, b.omega2_high
    for theta_f in fold_thetas(q, alpha):
        _, p_f = cf.loop_point(0.0, theta_f, alpha, k_hat)  # the double root at theta_f
        j = int(np.searchsorted(th, theta_f))
        # the neighbour on the side where both roots exist
        nb = j - 1 if j > 0 and np.isfinite(lo[j - 1]) and np.isfinite(hi[j - 1]) else j
        nb = min(nb, len(th) - 1)
        inside = cf.tip_state(theta_f, alpha, k_hat, p_f)[0] > -lhat
        w_lo = om_lo[nb] if inside else np.nan
        w_hi = om_hi[nb] if inside else np.nan
        th = np.insert(th, j, theta_f)
        lo, hi = np.insert(lo, j, p_f), np.insert(hi, j, p_f)
        om_lo, om_hi = np.insert(om_lo, j, w_lo), np.insert(om_hi, j, w_hi)
    return BranchCurves(b.q, b.alpha, th, lo, hi, om_lo, om_hi)


def _fig4(out, q, tilts_deg, lhat):
    from .equilibrium import loading_path

    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.6))
    snapped = False
    for k, a_deg in enumerate(tilts_deg):
        a = math.radians(a_deg)
        color = ("C0", "C6", "C2")[k]
        b = branch_curves_through_folds(q, a, 500, lhat)
        for p_branch, om in ((b.p_low, b.omega2_low), (b.p_high, b.omega2_high)):
            ok = np.isfinite(p_branch) & np.isfinite(om)
            ys, yu = _split_by_stability(b.theta_l, np.where(ok, p_branch, np.nan), om > 0)
            axes[0].plot(b.theta_l / math.pi, ys, color=color, **STABLE_STYLE)
            axes[0].plot(b.theta_l / math.pi, yu, color=color, **UNSTABLE_STYLE)
        path = loading_path(q, a, 500, lhat, stability=True)
        for e in path.events:
            if e.kind == "fold":
                axes[0].plot(e.theta_l / math.pi, e.p, "o", mfc="none", color=color)
        for ax, u in ((axes[1], path.u2), (axes[2], path.u1)):
            snapped |= _plot_path_curve(ax, path, u, path.p, color, label=f"alpha = {a_deg} deg")
    axes[0].set_xlabel("theta_l / pi")
    axes[0].set_ylabel("p")
    axes[0].set_ylim(0, 2.0)
    axes[0].set_xlim(0, 1)
    axes[1].set_xlabel("u2(lbar)/lbar")
    axes[2].set_xlabel("u1(lbar)/lbar")
    for ax in axes:
        ax.grid(alpha=0.3)
    if snapped:
        _snap_legend_entry(axes[1])
    axes[1].legend(fontsize=7)
    axes[1].set_ylim(0, 1.6)
    axes[2].set_ylim(0, 1.6)
    fig.suptitle(f"q = {q}: roots of the cubic and loading paths (paper Fig. 4); "
                 "stable solid, unstable dashed", fontsize=9)
    fig.tight_layout()
    name = os.path.join(out, f"fig4_paths_q{q}.png")
    fig.savefig(name, dpi=80)
    plt.close(fig)
    return name


def _fig5(out):
    from .equilibrium import restabilization_map

    m = restabilization_map(np.linspace(0.005, 1.0, 100), np.radians(np.linspace(0, 89.9, 100)))
    return plot_map(m, os.path.join(out, "fig5_restabilization_map.png"))


def _fig6(out, lhat):
    from .equilibrium import equilibrium_at_rotation
    from .stability import determinant

    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    states = []
    for theta, style, lab in ((0.1 * math.pi, "r-", "theta_l = 0.1 pi (stable)"),
                              (math.pi / 3, "b--", "theta_l = pi/3 (unstable)")):
        # pi/3 lies past the fold of q = 0.7, alpha = 5.49 deg, on the far low root
        states.append((equilibrium_at_rotation(0.7, math.radians(5.49), theta, "low", lhat),
                       style, lab))
    top = 1.1 * max(eq.omega2[2] for eq, _, _ in states)
    w = np.linspace(-1.0, top, 3000)
    for eq, style, lab in states:
        h = determinant(eq.q, eq.alpha, eq.p, eq.l_eq, eq.exit_curvature, lhat, w)
        ax.plot(w, np.sign(h) * np.log1p(np.abs(h)), style, lw=1.2,
                label=f"{lab}, p = {eq.p:.3f}: omega^2 = " + ", ".join(f"{x:.3g}" for x in eq.omega2))
        ax.plot(eq.omega2, np.zeros(3), "o", color=style[0], ms=4)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("omega^2 / Omega^2")
    ax.set_ylabel("sign(h) ln(1 + |h|)")
    ax.set_title(f"q = 0.7, alpha = 5.49 deg, lhat = {lhat} (paper Fig. 6)", fontsize=9)
    ax.legend(fontsize=6, loc="lower left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    name = os.path.join(out, "fig6_det_h.png")
    fig.savefig(name, dpi=80)
    plt.close(fig)
    return name


def _fig8(out, lhat):
    from .equilibrium import loading_path

    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), sharey=True)
    snapped = False
    for a_deg, color in ((9.0, "#e377c2"), (20.0, "#1f77b4")):
        path = loading_path(0.45, math.radians(a_deg), 500, lhat, stability=True)
        for ax, u in ((axes[0], path.u2), (axes[1], path.l_eq)):
            snapped |= _plot_path_curve(ax, path, u, path.p, color,
                                        label=f"alpha = {a_deg:g} deg")
    if snapped:
        _snap_legend_entry(axes[0])
    axes[0].set_xlabel("u2(lbar)/lbar")
    axes[1].set_xlabel("l_eq/lbar")
    axes[0].set_ylabel("p")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("q = 0.45: deflection and insertion (paper Fig. 8, theory)", fontsize=9)
    fig.tight_layout()
    name = os.path.join(out, "fig8_q0.45_paths.png")
    fig.savefig(name, dpi=80)
    plt.close(fig)
    return name


def paper_figures(out_dir: str, lhat: float = 0.5) -> list[str]:
    """Write every theory figure of the paper into ``out_dir`` (created if missing); returns
    the file names. The folder is checked before anything is computed; the figures are
    drawn into a temporary folder inside it and renamed into place together, so a failure
    leaves none of them (:class:`dynamics.cli_io.OutputSet`)."""
    import tempfile

    from .cli_io import OutputSet, check_output_dir
    from .validation import check_real

    lhat = check_real("lhat", lhat, 0.0, 100.0)
    out = check_output_dir("out", out_dir)
    with OutputSet() as outs:
        try:
            outs.folder(out)
            tmp = outs.scratch(tempfile.mkdtemp(prefix=".figures.", dir=out))
        except OSError as exc:  # e.g. /proc/figs: the checks pass, the file system refuses
            raise ValueError(f"out = {str(out_dir)!r}: cannot create files there "
                             f"({exc.strerror or exc}); allowed: a writable folder") from None
        names = [
            _fig2(str(tmp), lhat),
            _fig3(str(tmp), lhat),
            _fig4(str(tmp), 0.3, (20.0, 26.78, 40.0), lhat),
            _fig4(str(tmp), 0.7, (3.0, 5.49, 11.0), lhat),
            _fig5(str(tmp)),
            _fig6(str(tmp), lhat),
            _fig8(str(tmp), lhat),
        ]
        written = [str(outs.adopt(n, out / os.path.basename(n))) for n in names]
    return written
