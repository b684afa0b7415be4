"""``rodsleeve demo``'s plot (training/cli_demo.py ``_plot``): on Track it draws the reference
``u_ref(t)`` the agent tracks, beside the rod's ``u2`` (review s17, item 12)."""

import numpy as np


def _demo(env_id, tmp_path, kept):
    import rodsleeve_cli

    import warnings

    with warnings.catch_warnings():  # e.g. "the shipped policy is not used" (quasistatic)
        warnings.simplefilter("ignore", UserWarning)
        rc = rodsleeve_cli.main(["demo", "--env", env_id, "--model", "quasistatic",
                                 "--frames", "40", "--out", str(tmp_path), "--json"])
    assert rc == 0
    (fig,) = [f for f in kept if f is not None and len(f.axes) >= 3]
    return fig.axes[1]  # deflection and insertion over time


def test_track_demo_plot_draws_the_reference(tmp_path, kept_figures, capsys):
    ax = _demo("RodSleeve/Track-v0", tmp_path, kept_figures)
    lines = {line.get_label(): line for line in ax.get_lines()}
    ref = [k for k in lines if k.startswith("u_ref")]
    assert ref, f"no u_ref line among {sorted(lines)}"
    t, u_ref = (np.asarray(v, dtype=float) for v in lines[ref[0]].get_data())
    t2, u2 = (np.asarray(v, dtype=float) for v in lines["u2 (rod)"].get_data())
    np.testing.assert_array_equal(t, t2)
    assert u_ref.max() > 0.01 and u_ref.min() >= 0.0
    # the quasi-static scripted schedule tracks it (its tracking error is ~0 there)
    assert np.mean(np.abs(u2 - u_ref)) / u_ref.max() < 0.02
    assert ref[0] in [x.get_text() for x in ax.get_legend().get_texts()]


def test_other_tasks_draw_no_reference(tmp_path, kept_figures, capsys):
    ax = _demo("RodSleeve/Restabilize-v0", tmp_path, kept_figures)
    assert not [line for line in ax.get_lines() if line.get_label().startswith("u_ref")]


def test_demo_oracle_path_breaks_at_a_snap(tmp_path, kept_figures):
    """The left panel's oracle paths: a snap (q 0.45, 20 deg: u2 0.44 -> 0.82 at p 0.348) is
    a gap and an arrow, not a dashed line of equilibria."""
    import math
    from types import SimpleNamespace

    from dynamics.equilibrium import loading_path
    from training.cli_demo import _plot

    q, lhat, alpha = 0.45, 0.5, math.radians(20.0)
    cfg = SimpleNamespace(q=q, lhat=lhat, model_kind="quasistatic", task="restabilize")
    env = SimpleNamespace(unwrapped=SimpleNamespace(config=cfg))
    n = 20
    t = np.linspace(0.0, 1.0, n)
    rows = np.column_stack([t, np.linspace(0.0, 0.5, n), np.full(n, alpha), np.zeros(n),
                            np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)])
    _plot(rows, env, tmp_path / "demo.png", "RodSleeve/Restabilize-v0")
    (fig,) = [f for f in kept_figures if f is not None and len(f.axes) >= 3]
    ax = fig.axes[0]
    lp = loading_path(q, alpha, 600, lhat)
    (snap,) = [e for e in lp.events if e.kind == "snap"]
    a = (lp.u2[snap.index], lp.p[snap.index])
    b = (lp.u2[snap.index + 1], lp.p[snap.index + 1])
    (path_line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("oracle path")]
    x, y = (np.asarray(v, dtype=float) for v in path_line.get_data())
    for k in range(len(x) - 1):  # no drawn segment joins the states before and after
        assert not ((x[k], y[k]) == a and (x[k + 1], y[k + 1]) == b)
    arrows = [c for c in ax.texts if getattr(c, "arrow_patch", None) is not None]
    assert any(np.allclose(c.xy, b) and np.allclose(c.xyann, a) for c in arrows)
    assert any("snap" in tx.get_text() for tx in ax.get_legend().get_texts())
