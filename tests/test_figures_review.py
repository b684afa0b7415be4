"""The oracle's figures against review s17 (items 7-10): the perfect rod just past q = 1 at
lhat ~ 0, the root curves through their folds, snaps drawn as jumps (not as equilibria), and
the restabilization map's labels, inset and fit only where they apply."""

import math
import warnings

import numpy as np
import pytest

from dynamics import _closed_form as cf
from dynamics import figures
from dynamics.equilibrium import loading_path, restabilization_map
from dynamics.params import spring_stiffness_from_q


def _segments_joining(ax, a, b):
    """Lines of ``ax`` that join the points ``a`` and ``b`` by one straight, drawn segment."""
    found = []
    for line in ax.get_lines():
        x, y = (np.asarray(v, dtype=float) for v in line.get_data())
        for i in range(len(x) - 1):
            pair = ((x[i], y[i]), (x[i + 1], y[i + 1]))
            if not np.all(np.isfinite(pair)):
                continue
            if {pair[0], pair[1]} == {tuple(a), tuple(b)}:
                found.append(line)
    return found


def _snap_arrows(ax):
    return [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None]


# --------------------------------------------------------------------------- item 7
@pytest.mark.parametrize("q, lhat", [(1.2, 0.0), (1.2, 0.02), (1.01, 0.01)])
@pytest.mark.parametrize("stability", [False, True])
def test_perfect_rod_just_past_q_one_at_small_lhat_is_ejected_at_the_bifurcation(q, lhat,
                                                                                 stability):
    """No bent state in the sleeve carries the bifurcation load: the subcritical snap ejects
    the rod. The path is the straight part, ending with the bifurcation and that snap (no
    landing state), as an ejecting snap of a tilted rod ends its path."""
    n = 40
    path = loading_path(q, 0.0, n, lhat, stability=stability)
    p_cr = float(cf.cubic_t_roots(4.0 / (27.0 * q))[0])
    assert len(path.p) == n and path.success
    assert [e.kind for e in path.events] == ["bifurcation", "snap"]
    bif, snap = path.events
    assert bif.index == snap.index == n - 1
    assert bif.p == snap.p == p_cr == path.p[-1]
    assert snap.theta_l_after is None
    np.testing.assert_array_equal(path.u2, 0.0)
    np.testing.assert_array_equal(path.theta_l, 0.0)
    np.testing.assert_allclose(path.l_eq, path.p)
    if stability:
        assert path.stable.all()


def test_perfect_rod_at_lhat_point_one_is_unchanged():
    """The case that worked (lhat = 0.1): bifurcation, snap onto the bent branch, ejection."""
    path = loading_path(1.2, 0.0, 50, 0.1)
    kinds = [(e.kind, round(e.p, 4)) for e in path.events]
    assert kinds == [("bifurcation", 0.1866), ("snap", 0.1866), ("ejection", 0.1946)]
    assert path.l_eq[-1] == pytest.approx(-0.1)


def test_path_and_figures_cli_at_lhat_zero(tmp_path, capsys):
    import rodsleeve_cli

    assert rodsleeve_cli.main(["path", "--q", "1.2", "--alpha-deg", "0", "--lhat", "0",
                               "--no-stability"]) == 0
    out = capsys.readouterr().out
    assert "event bifurcation" in out and "event snap" in out
    # the figure that crashed (Fig. 2 draws q = 1.2, alpha = 0)
    name = figures._fig2(str(tmp_path), 0.0)
    assert (tmp_path / "fig2_deformed_shapes.png").stat().st_size > 0 and name


# --------------------------------------------------------------------------- item 8
CASES_FOLDS = [(0.3, 20.0), (0.3, 26.78), (0.7, 3.0), (0.7, 5.49)]


@pytest.mark.parametrize("q, a_deg", CASES_FOLDS)
def test_branch_curves_pass_through_the_oracle_folds(q, a_deg):
    alpha = math.radians(a_deg)
    k_hat = spring_stiffness_from_q(q)
    folds = figures.fold_thetas(q, alpha)
    assert len(folds) == 2 and folds[0] < folds[1] < math.pi / 2 - alpha
    for t in folds:  # the discriminant vanishes there
        assert float(cf.fold_function(t, alpha)) == pytest.approx(4 * k_hat / 27, rel=1e-12)
    # the near fold is the loading path's
    ev = [e for e in loading_path(q, alpha, 200, 0.5).events if e.kind == "fold"][0]
    assert folds[0] == ev.theta_l
    b = figures.branch_curves_through_folds(q, alpha, 200, 0.5)
    both = np.isfinite(b.p_low) & np.isfinite(b.p_high)
    edges = np.flatnonzero(both[1:] != both[:-1])
    ends = sorted({int(j) if both[j] else int(j) + 1 for j in edges})
    # (the high root also ends where c = 0, theta_l = pi/2 - alpha: there it tends to infinity)
    ends = [j for j in ends if b.theta_l[j] < math.pi / 2 - alpha - 0.05]
    assert [float(b.theta_l[j]) for j in ends] == list(folds)
    for j in ends:  # the low and high roots meet there, at the double root 1/(3c)
        assert b.p_low[j] == b.p_high[j]
        c = float(cf.geometry(b.theta_l[j], alpha)[1])
        # (to ~sqrt(eps): a double root; the oracle's loop state there, as the path's fold)
        assert b.p_low[j] == pytest.approx(1.0 / (3.0 * c), rel=1e-7)
    assert folds[0] in b.theta_l and b.p_low[list(b.theta_l).index(folds[0])] == ev.p
    assert np.all(np.diff(b.theta_l) > 0)


def test_no_fold_without_restabilization():
    assert figures.fold_thetas(0.3, math.radians(40.0)) == ()
    assert figures.fold_thetas(1.2, math.radians(5.0)) == ()


def test_fig4_draws_low_and_high_roots_joining_at_each_fold(tmp_path, kept_figures):
    q, a_deg = 0.3, 20.0
    figures._fig4(str(tmp_path), q, (a_deg,), 0.5)
    ax = kept_figures[-1].axes[0]
    k_hat = spring_stiffness_from_q(q)
    alpha = math.radians(a_deg)
    # the folds, located here independently: c D^2 = 4 k_hat / 27 on either side of its max
    from scipy.optimize import brentq, minimize_scalar

    g = lambda t: float(cf.fold_function(t, alpha)) - 4 * k_hat / 27  # noqa: E731
    top = minimize_scalar(lambda t: -g(t), bounds=(1e-6, math.pi / 2 - alpha - 1e-6),
                          method="bounded", options={"xatol": 1e-12}).x
    folds = [brentq(g, 1e-9, top, xtol=1e-15), brentq(g, top, math.pi / 2 - alpha, xtol=1e-15)]
    for t in folds:
        p_f = cf.loop_point(0.0, t, alpha, k_hat)[1]
        ending = 0
        for line in ax.get_lines():
            if line.get_linestyle() in ("None", ""):  # the fold marker
                continue
            x, y = (np.asarray(v, dtype=float) for v in line.get_data())
            ending += int(np.any((np.abs(x - t / math.pi) < 1e-9) & (np.abs(y - p_f) < 1e-6)))
        assert ending >= 2, f"fold at theta_l/pi = {t / math.pi:.4f}: the roots do not meet"
    assert figures.fold_thetas(q, alpha) == pytest.approx(folds, abs=1e-12)


# --------------------------------------------------------------------------- item 9
def _snap_pairs(path, x):
    return [((x[e.index], path.p[e.index]), (x[e.index + 1], path.p[e.index + 1]))
            for e in path.events if e.kind == "snap" and e.index + 1 < len(path.p)]


def test_plot_path_draws_no_line_across_a_snap(tmp_path, kept_figures):
    path = loading_path(0.45, math.radians(20.0), 300, 0.5, stability=True)
    assert any(e.kind == "snap" for e in path.events)
    figures.plot_path(path, str(tmp_path / "p.png"))
    fig = kept_figures[-1]
    for ax, u in zip(fig.axes[:2], (path.u2, path.u1)):
        pairs = _snap_pairs(path, u)
        assert pairs
        for a, b in pairs:
            assert not _segments_joining(ax, a, b)
        arrows = _snap_arrows(ax)
        assert len(arrows) == len(pairs)
        assert figures.SNAP_LABEL in [t.get_text() for t in ax.get_legend().get_texts()]


def test_fig8_draws_no_line_across_the_snap(tmp_path, kept_figures):
    figures._fig8(str(tmp_path), 0.5)
    fig = kept_figures[-1]
    path = loading_path(0.45, math.radians(20.0), 500, 0.5, stability=True)
    for ax, u in zip(fig.axes, (path.u2, path.l_eq)):
        pairs = _snap_pairs(path, u)
        assert pairs
        for a, b in pairs:
            assert not _segments_joining(ax, a, b)
        assert len(_snap_arrows(ax)) == len(pairs)
    assert figures.SNAP_LABEL in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_fig2_tip_trajectory_breaks_at_the_snap(tmp_path, kept_figures):
    figures._fig2(str(tmp_path), 0.5)
    fig = kept_figures[-1]
    ax = fig.axes[2]  # q = 1.2, alpha = 0: the subcritical snap at the bifurcation
    path = loading_path(1.2, 0.0, 300, 0.5)
    X, Y = figures._to_drawing(path.alpha, 1 + path.u1, path.u2)
    pairs = [((X[e.index], Y[e.index]), (X[e.index + 1], Y[e.index + 1]))
             for e in path.events if e.kind == "snap"]
    assert pairs
    for a, b in pairs:
        assert not _segments_joining(ax, a, b)
    assert len(_snap_arrows(ax)) == len(pairs)


def test_path_helper_keeps_paths_without_snaps_whole(kept_figures):
    import matplotlib.pyplot as plt

    path = loading_path(0.3, math.radians(20.0), 200, 0.5, stability=True)
    fig, ax = plt.subplots()
    assert not figures._plot_path_curve(ax, path, path.u2, path.p, "C0")
    drawn = sum(int(np.isfinite(line.get_ydata()).sum()) for line in ax.get_lines())
    assert drawn >= len(path.p)  # every point drawn (joins at stability changes counted twice)
    assert not _snap_arrows(ax)
    plt.close(fig)


# --------------------------------------------------------------------------- item 10
def _map(q_lo, q_hi, nq, na):
    return restabilization_map(np.linspace(q_lo, q_hi, nq), np.radians(np.linspace(0, 89.9, na)))


def test_map_without_restabilization_has_no_label_inset_or_warning(tmp_path, kept_figures):
    m = _map(1.5, 3.0, 3, 3)
    assert not m.restabilizes.any()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figures.plot_map(m, str(tmp_path / "m.png"))
    ax = kept_figures[-1].axes[0]
    texts = [t.get_text() for t in ax.texts]
    assert "restabilization" not in texts
    assert "no restabilization on this grid" in texts
    assert not ax.child_axes  # no empty inset
    assert not ax.collections  # nothing shaded


def test_map_cli_without_restabilization_prints_no_warning(tmp_path, capsys):
    import rodsleeve_cli

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rc = rodsleeve_cli.main(["map", "--q-min", "1.5", "--q-max", "3", "--q-points", "3",
                                 "--alpha-points", "3", "--plot", str(tmp_path / "m5.png"),
                                 "--out-json", str(tmp_path / "m5.json")])
    assert rc == 0
    assert "Warning" not in capsys.readouterr().err


def test_map_label_fit_and_inset_stay_on_the_grid(tmp_path, kept_figures):
    m = _map(0.2, 0.4, 12, 30)
    figures.plot_map(m, str(tmp_path / "m.png"))
    fig = kept_figures[-1]
    ax = fig.axes[0]
    fig.canvas.draw()
    (label,) = [t for t in ax.texts if t.get_text() == "restabilization"]
    qx, ay = label.get_position()
    assert 0.2 <= qx <= 0.4
    i = int(np.argmin(np.abs(m.q - qx)))
    assert math.radians(ay) < m.alpha_max[i]  # inside the shaded region
    (fit,) = [line for line in ax.get_lines() if "cerchio" in line.get_label()]
    assert fit.get_xdata().min() >= 0.2 - 1e-12 and fit.get_xdata().max() <= 0.4 + 1e-12
    (ins,) = ax.child_axes
    box = ins.get_window_extent()
    for t in ins.texts:
        bb = t.get_window_extent()
        assert box.x0 <= bb.x0 and bb.x1 <= box.x1 and box.y0 <= bb.y0 and bb.y1 <= box.y1


def test_full_map_keeps_the_paper_label_spot(tmp_path, kept_figures):
    m = _map(0.005, 1.0, 40, 40)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figures.plot_map(m, str(tmp_path / "m.png"))
    ax = kept_figures[-1].axes[0]
    (label,) = [t for t in ax.texts if t.get_text() == "restabilization"]
    assert label.get_position() == (0.15, 10.0)
    assert len(ax.child_axes) == 1


# --------------------------------------------------------------------------- item 11
#: The matplotlib that drew docs/figures/fig*.png (the pixel comparison needs the same one).
FIGURES_MATPLOTLIB = "3.11.2"


def test_shipped_paper_figures_are_the_commands_output(tmp_path):
    """docs/figures/fig*.png are what ``rodsleeve figures --out docs/figures`` writes now
    (fig2 was stale: drawn before the paths ended with their ejection)."""
    from pathlib import Path

    import matplotlib
    from PIL import Image

    # the matplotlib that drew them: pixel for pixel; another one rasterizes text and
    # antialiasing a little differently, so there the same size and at most 5 % of the pixels
    same_matplotlib = matplotlib.__version__ == FIGURES_MATPLOTLIB
    docs = Path(__file__).resolve().parents[1] / "docs" / "figures"
    written = figures.paper_figures(str(tmp_path))
    assert len(written) == 7
    for name in written:
        shipped = docs / Path(name).name
        new = np.asarray(Image.open(name))
        old = np.asarray(Image.open(shipped))
        assert new.shape == old.shape, shipped.name
        differ = int(np.any(new != old, axis=-1).sum())
        allowed = 0 if same_matplotlib else int(0.05 * new.shape[0] * new.shape[1])
        assert differ <= allowed, (
            f"{shipped.name}: {differ} pixels differ (matplotlib {matplotlib.__version__}, "
            f"the figures' {FIGURES_MATPLOTLIB}); regenerate with "
            "python -m rodsleeve_cli figures --out docs/figures")
