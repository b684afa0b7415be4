"""Rendering fixes of the outside review s17 (items 1, 5, 6): the quasi-static shape at and
past ejection, human mode without a display, and the frame's scale at large lhat."""

import math

import gymnasium
import numpy as np
import pytest

import envs
from dynamics import quasistatic as qs
from envs import _kernels as kernels
from envs.base import ARGUMENTS

RESTABILIZE, TILT, TRACK = envs.ENV_IDS
ROD, GHOST = (30, 50, 120), (190, 205, 235)
SPRING, BOTTOM = (200, 120, 20), (80, 80, 80)
# the default scene's layout (lhat 0.5): 118 px per lbar, the sleeve exit at pixel (200, 150)
DEFAULT_SCALE, DEFAULT_EXIT = 118.0, (200.0, 150.0)


def _to_px(x, y, alpha, scale=DEFAULT_SCALE, exit_px=DEFAULT_EXIT):
    """Sleeve-frame point [lbar] to pixels, as documented in envs/rendering.py."""
    X = -math.sin(alpha) * x - math.cos(alpha) * y
    Y = math.cos(alpha) * x - math.sin(alpha) * y
    return exit_px[0] + scale * X, exit_px[1] - scale * Y


def _nearest(frame, color, px, py):
    """Distance [px] from (px, py) to the nearest pixel centre of ``color``."""
    j, i = np.nonzero(np.all(frame == color, axis=2))
    return float(np.min(np.hypot(i + 0.5 - px, j + 0.5 - py))) if j.size else math.inf


def _count(frame, color):
    return int(np.all(frame == color, axis=2).sum())


# ---------------------------------------------------------------- 1: the ejected end state
@pytest.fixture(scope="module")
def ejected():
    """Tilt-v0 at alpha 40 deg under a constant load rate 0.005 (review: 0.002, same end
    state, 2.5 times fewer steps): every fidelity ejects after 2240 steps (112 T0)."""
    out = {}
    for model in ("quasistatic", "auto", "modal"):
        env = gymnasium.make(TILT, model=model, render_mode="rgb_array",
                             alpha=math.radians(40.0), max_episode_steps=100000)
        env.reset(seed=0)
        while True:
            _, _, te, tr, info = env.step(np.array([0.005, 0.0], dtype=np.float32))
            if te or tr:
                break
        out[model] = (env, info, env.render())
    return out


@pytest.mark.parametrize("model", ["quasistatic", "auto"])
def test_quasistatic_rod_is_drawn_bent_at_ejection(ejected, model):
    env, info, frame = ejected[model]
    lhat = env.unwrapped.config.lhat
    assert info["outcome"] == "ejected" and info["l_in"] <= -lhat
    assert info["dynamic_active"] == 0.0  # auto: quasi-static at the end
    assert info["theta_tip"] > 1.5  # bent past 90 deg: far from a straight stub
    px, py = _to_px(1.0 + info["u1"], info["u2"], info["alpha"])
    assert _nearest(frame, ROD, px, py) < 3.0  # the drawn rod ends at info's tip
    # and the straight stub is gone: no rod pixel where its end would be
    sx, sy = _to_px(1.0 - info["l_in"], 0.0, info["alpha"])
    assert _nearest(frame, ROD, sx, sy) > 20.0


@pytest.mark.parametrize("model", ["quasistatic", "auto", "modal"])
def test_oracle_ghost_ends_at_the_oracle_tip_at_ejection(ejected, model):
    env, info, frame = ejected[model]
    raw = env.unwrapped
    qst = raw._episode[kernels.E_QS:kernels.E_QS + qs.QS_STATE_SIZE]
    assert qst[qs.QS_L] <= -raw.config.lhat  # the oracle's state is ejected too
    x_tip, y_tip = 1.0 + qst[qs.QS_U1], qst[qs.QS_U2]
    gx, gy = raw._renderer._ghost(qst)
    assert math.hypot(gx[-1] - x_tip, gy[-1] - y_tip) < 1e-6  # lbar
    assert abs(gx[0]) < 1e-12 and abs(gy[0]) < 1e-12  # drawn from the exit
    px, py = _to_px(x_tip, y_tip, qst[qs.QS_ALPHA])
    assert _nearest(frame, GHOST, px, py) < 3.0
    if model == "modal":  # the model's own rod ends at info's tip as well
        px, py = _to_px(1.0 + info["u1"], info["u2"], info["alpha"])
        assert _nearest(frame, ROD, px, py) < 3.0


# ---------------------------------------------------------------- 5: human mode, no display
def test_human_mode_under_a_non_interactive_backend_raises_clearly():
    import matplotlib

    matplotlib.use("agg")  # what matplotlib falls back to with no display
    env = gymnasium.make(RESTABILIZE, model="quasistatic", render_mode="human")
    with pytest.raises(RuntimeError, match=r"(?s)non-interactive.*rgb_array"):
        env.reset(seed=0)  # the first frame (reset renders in human mode)
    env.close()


def test_human_mode_accepts_an_interactive_backend(monkeypatch):
    import matplotlib

    from envs import rendering

    monkeypatch.setattr(matplotlib, "get_backend", lambda: "TkAgg")
    rendering._check_interactive_backend()  # no error
    monkeypatch.setattr(matplotlib, "get_backend", lambda: "agg")
    with pytest.raises(RuntimeError, match="rgb_array"):
        rendering._check_interactive_backend()


# ---------------------------------------------------------------- 6: the frame at large lhat
LHAT_MAX = ARGUMENTS["lhat"].high


@pytest.mark.parametrize("lhat", sorted({0.05, 0.5, 2.0, 4.0, LHAT_MAX}))
def test_sleeve_bottom_spring_and_inner_end_in_frame(lhat):
    env = gymnasium.make(RESTABILIZE, model="quasistatic", render_mode="rgb_array", lhat=lhat)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (400, 400, 3)
    assert _count(frame, SPRING) > 100
    assert _count(frame, BOTTOM) > 20
    # the inner end of the rod, where the spring meets it, is drawn
    sj, si = np.nonzero(np.all(frame == SPRING, axis=2))
    rj, ri = np.nonzero(np.all(frame == ROD, axis=2))
    assert np.hypot(si[:, None] - ri[None, :], sj[:, None] - rj[None, :]).min() <= 3.0
    r = env.unwrapped._renderer
    if lhat <= 0.5:  # the default look is kept
        assert (r.scale, r.exit_x, r.exit_y) == (DEFAULT_SCALE, *DEFAULT_EXIT)
    # every drawn point of the sleeve, and 1 lbar of outside rod, is inside the frame
    a = env.unwrapped.config.alpha
    for x, y in ((-(lhat + 1.15), 0.0), (0.0, 0.0), (1.0, 0.0)):
        px, py = _to_px(x, y, a, r.scale, (r.exit_x, r.exit_y))
        assert 0 <= px < 400 and 0 <= py < 400


@pytest.mark.parametrize("lhat", sorted({0.5, 2.0, LHAT_MAX}))
def test_large_lhat_fits_at_the_steepest_tilt(lhat):
    # q = 0.05 has the largest alpha_max (62 deg); Tilt's working tilt is above it
    env = gymnasium.make(TILT, model="quasistatic", render_mode="rgb_array", lhat=lhat,
                         q=0.05)
    env.reset(seed=0)
    frame = env.render()
    assert math.degrees(env.unwrapped.config.alpha) > 62.0
    assert _count(frame, SPRING) > 100 and _count(frame, BOTTOM) > 20
