"""``rodsleeve demo``'s plot (training/cli_demo.py ``_plot``): on Track it draws the reference
``u_ref(t)`` the agent tracks, beside the rod's ``u2`` (review s17, item 12)."""

import numpy as np
import pytest


@pytest.fixture
def kept_figures(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kept = []
    real_close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    yield kept
    for fig in kept:
        real_close(fig)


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
