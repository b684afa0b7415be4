"""Pictures of the rod-sleeve scene: a numba rasterizer (no matplotlib, well under 1 ms/frame).

The frame is drawn in the lab frame, with the dead load pointing down: the sleeve axis
``e_x`` maps to ``(-sin alpha, cos alpha)`` and ``e_y`` to ``(-cos alpha, -sin alpha)``, so
that ``P (-cos alpha, sin alpha)`` is vertical. Shown: the sleeve (grey walls), the part of
the rod inside it and the axial spring (zigzag) at its inner end, the rod outside (dark
blue; the model's shape, or the quasi-static one), the oracle's quasi-static equilibrium at
the current load and tilt as a ghost (light), the load arrow at the tip (red, length
``p``), the configurational force ``F_c = M^2/(2B)`` at the exit (green, along the sleeve
axis outward, length ``F_c / (k lbar)`` times 4), and a bar for the load.

The drawing scales with the scene: ``_SCALE`` = 118 px/lbar with the exit at ``_EXIT_PX``
while the sleeve fits (``lhat`` up to 0.9 at tilts up to 52 deg, the default 0.5
included), a smaller scale above, so that the sleeve bottom, the spring and the inner end of
the rod stay in the 400x400 frame for every ``lhat`` the envs accept (0.05-4) and every tilt
of the env (:func:`layout`). Lengths (rod, sleeve, spring, the arrows' lengths) scale; line
widths, the wall gap, the spring's zigzag and the arrowheads keep their size in pixels.

``human`` mode shows the frames with matplotlib (imported lazily); it needs an interactive
matplotlib backend and raises ``RuntimeError`` at the first frame under a non-interactive
one (``agg``, the fallback with no display), as Gymnasium's own envs fail with no display.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dynamics import quasistatic as qs

from . import _kernels as kernels

__all__ = ["Renderer", "draw_polyline", "layout"]

SIZE = 400
_SCALE = 118.0        # pixels per lbar at the default scene (the largest scale)
_EXIT_PX = (200.0, 150.0)
_N_SHAPE = 24
_SLEEVE_EXTRA = 1.15  # the drawn sleeve reaches lhat + this beyond the exit [lbar]
_TOP_PX = 32.0        # room above the exit: the outside rod, 1 lbar, ends here at alpha 0
_MARGIN_PX = 8.0      # kept free at the bottom and right edges (the walls' width)
_NON_INTERACTIVE = ("agg", "cairo", "pdf", "pgf", "ps", "svg", "template")


def layout(lhat: float, alpha_max: float) -> tuple[float, float, float]:
    """``(scale [px/lbar], exit_x, exit_y)`` of the frame for a scene of inside length
    ``lhat`` and tilts up to ``alpha_max`` [rad].

    The sleeve (depth ``lhat + 1.15``, downwards and to the right by ``alpha``) and 1 lbar of
    outside rod above the exit must fit: ``32 + scale (1 + depth) <= 392`` and ``200 + scale
    depth sin(alpha_max) <= 392``; the scale is the largest such, at most 118 (the default
    scene's look: exit at (200, 150)).
    """
    depth = lhat + _SLEEVE_EXTRA
    scale = min(_SCALE, (SIZE - _MARGIN_PX - _TOP_PX) / (1.0 + depth))
    s = math.sin(min(max(alpha_max, 0.0), 0.5 * math.pi))
    if s > 0.0:
        scale = min(scale, (SIZE - _MARGIN_PX - _EXIT_PX[0]) / (depth * s))
    return scale, _EXIT_PX[0], _TOP_PX + scale


def _check_interactive_backend():
    """Raise ``RuntimeError`` unless matplotlib's backend can show a window (human mode)."""
    try:
        import matplotlib
    except ImportError as exc:
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled(
            'render_mode="human" needs matplotlib, run `pip install matplotlib`; or use '
            'render_mode="rgb_array"') from exc
    try:
        import matplotlib.pyplot  # noqa: F401  (resolves the automatic backend)
    except ImportError as exc:  # a requested backend (MPLBACKEND) that cannot load
        raise RuntimeError(f'render_mode="human" cannot show frames: matplotlib\'s backend '
                           f'failed to load ({exc}); use render_mode="rgb_array"') from exc
    backend = str(matplotlib.get_backend())
    if backend.lower() in _NON_INTERACTIVE:
        raise RuntimeError(
            f'render_mode="human" cannot show frames: matplotlib\'s backend is {backend!r}, '
            "which is non-interactive (matplotlib falls back to it with no display or when an "
            "interactive backend cannot start; or MPLBACKEND / matplotlib.use() chose it): "
            'frames would not be shown. Use render_mode="rgb_array" (render() returns the '
            "frame) or run with a display and an interactive backend (e.g. MPLBACKEND=TkAgg "
            "or QtAgg).")


@numba.njit(cache=True)
def draw_polyline(img, xs, ys, width, r, g, b):
    """Thick polyline in pixel coordinates ``xs, ys`` (n,) on ``img`` (H, W, 3) uint8."""
    H = img.shape[0]
    W = img.shape[1]
    hw = 0.5 * width
    for k in range(xs.shape[0] - 1):
        x0 = xs[k]
        y0 = ys[k]
        x1 = xs[k + 1]
        y1 = ys[k + 1]
        dx = x1 - x0
        dy = y1 - y0
        l2 = dx * dx + dy * dy
        i0 = max(int(min(x0, x1) - hw - 1), 0)
        i1 = min(int(max(x0, x1) + hw + 2), W)
        j0 = max(int(min(y0, y1) - hw - 1), 0)
        j1 = min(int(max(y0, y1) + hw + 2), H)
        for j in range(j0, j1):
            for i in range(i0, i1):
                px = i + 0.5 - x0
                py = j + 0.5 - y0
                t = 0.0
                if l2 > 0.0:
                    t = min(max((px * dx + py * dy) / l2, 0.0), 1.0)
                ex = px - t * dx
                ey = py - t * dy
                if ex * ex + ey * ey <= hw * hw:
                    img[j, i, 0] = r
                    img[j, i, 1] = g
                    img[j, i, 2] = b


@numba.njit(cache=True)
def _to_px(x, y, alpha, scale, exit_x, exit_y, out_x, out_y):
    """Sleeve-frame points to pixels (load pointing down the image)."""
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    for i in range(x.shape[0]):
        X = -sa * x[i] - ca * y[i]
        Y = ca * x[i] - sa * y[i]
        out_x[i] = exit_x + scale * X
        out_y[i] = exit_y - scale * Y


@numba.njit(cache=True)
def _model_shape(state, phi_fine, n_modes, x_out, y_out):
    """Outside shape of a model state on the fine grid: ``theta = sum a_j phi_j`` and the
    positions by the trapezoid rule. ``phi_fine`` (N, M)."""
    M = phi_fine.shape[1]
    L = 1.0 - state[0]
    h = L / (M - 1)
    x_out[0] = 0.0
    y_out[0] = 0.0
    c_prev = 1.0
    s_prev = 0.0
    for i in range(1, M):
        th = 0.0
        for j in range(n_modes):
            th += state[1 + j] * phi_fine[j, i]
        c = math.cos(th)
        s = math.sin(th)
        x_out[i] = x_out[i - 1] + 0.5 * h * (c + c_prev)
        y_out[i] = y_out[i - 1] + 0.5 * h * (s + s_prev)
        c_prev = c
        s_prev = s


class Renderer:
    """Draws frames of one env (a :class:`envs.base.EnvConfig` and its packed arrays)."""

    def __init__(self, config):
        self.config = config
        self._fig = None
        self._img = np.empty((SIZE, SIZE, 3), dtype=np.uint8)
        self._px = np.empty(64)
        self._py = np.empty(64)
        if config.dynamic:
            from dynamics.model import mode_values

            xi = np.linspace(0.0, 1.0, 33)
            self._phi = np.empty((config.model_modes, xi.size))
            mode_values(xi, config.model_modes, self._phi)
        self._ghost_cache = {}
        # the largest tilt the env can draw: its tilt, range, and any reset option's tilt
        a_hi = max(float(config.alpha), float(getattr(config, "tilt_hi", 0.0)),
                   float(getattr(config, "alpha_range", (0.0, 0.0))[1]),
                   float(getattr(config, "usable_alpha", (0.0, 0.0))[1]))
        #: pixels per lbar and the exit's pixel position (:func:`layout`)
        self.scale, self.exit_x, self.exit_y = layout(float(config.lhat), a_hi)
        # glyphs (wall gap, spring zigzag, arrowheads) are given in lbar at the default
        # scale: this factor keeps their size in pixels
        self._g = _SCALE / self.scale

    def to_px(self, x, y, alpha):
        """Pixel coordinates ``(px, py)`` of sleeve-frame points ``x, y`` [lbar]."""
        x = np.atleast_1d(np.asarray(x, float))
        y = np.atleast_1d(np.asarray(y, float))
        px, py = np.empty(x.size), np.empty(x.size)
        _to_px(x, y, float(alpha), self.scale, self.exit_x, self.exit_y, px, py)
        return px, py

    def _ghost(self, q_state):
        """The oracle's equilibrium shape (x, y) at the quasi-static state (cached)."""
        from dynamics.equilibrium import Equilibrium, shape

        th, p, a = (float(q_state[qs.QS_THETA]), float(q_state[qs.QS_P]),
                    float(q_state[qs.QS_ALPHA]))
        key = (round(th, 4), round(p, 4), round(a, 4))
        got = self._ghost_cache.get(key)
        if got is not None:
            return got
        cfg = self.config
        l_eq = float(q_state[qs.QS_L])
        # the outside part, drawn from the exit. At and past ejection (l_eq <= -lhat) the
        # state is still the oracle's bent equilibrium (its tip at (1 + u1, u2)): drawn as
        # such, ``shape`` told the longer outside length by an lhat of at least -l_eq. A
        # fully inserted state (l_eq >= 1) has no outside part (a point at the exit); a
        # straight or non-finite state a straight stub
        if not math.isfinite(l_eq):
            l_eq = 0.0
        l_eq = min(l_eq, 1.0)
        x = y = None
        if th > 0.0 and p > 0.0 and l_eq < 1.0:
            eq = Equilibrium(cfg.q, a, p, max(cfg.lhat, -l_eq), th, l_eq,
                             float(q_state[qs.QS_U1]), float(q_state[qs.QS_U2]),
                             float(q_state[qs.QS_KAPPA]), 0.0, "low")
            try:
                _, x, y = shape(eq, np.linspace(l_eq, 1.0, _N_SHAPE))
            except ValueError:
                x = None
        if x is None:
            s = np.linspace(l_eq, 1.0, _N_SHAPE)
            x, y = s - l_eq, np.zeros_like(s)
        if len(self._ghost_cache) > 2048:
            self._ghost_cache.clear()
        self._ghost_cache[key] = (x, y)
        return x, y

    def _line(self, x, y, alpha, width, color):
        n = len(x)
        px, py = self._px[:n], self._py[:n]
        _to_px(np.asarray(x, float), np.asarray(y, float), alpha, self.scale, self.exit_x,
               self.exit_y, px, py)
        draw_polyline(self._img, px, py, width, *color)

    def draw(self, consts_row, episode_row, info_row) -> np.ndarray:
        """One (400, 400, 3) uint8 frame."""
        cfg = self.config
        img = self._img
        img[:] = 255
        alpha = float(episode_row[kernels.E_ALPHA])
        lhat = cfg.lhat
        qst = episode_row[kernels.E_QS:kernels.E_QS + qs.QS_STATE_SIZE]
        if cfg.dynamic and not (cfg.adaptive and episode_row[kernels.E_MODE] == 0.0):
            y_state = episode_row[kernels.E_DYN:]
            l_in = float(y_state[0])
        else:
            y_state = None
            l_in = float(qst[qs.QS_L])
        # sleeve walls and bottom (fixed), from the exit to beyond the spring's seat
        g = self._g
        depth = lhat + _SLEEVE_EXTRA
        w = 0.035 * g
        self._line([0.0, -depth], [w, w], alpha, 3.0, (120, 120, 120))
        self._line([0.0, -depth], [-w, -w], alpha, 3.0, (120, 120, 120))
        self._line([-depth, -depth], [-w, w], alpha, 4.0, (80, 80, 80))
        # spring: zigzag from the seat to the inner end of the rod
        x_end = -(l_in + lhat)
        n_z = 12
        zx = np.linspace(-depth, x_end, 2 * n_z + 1)
        zy = np.zeros_like(zx)
        zy[1:-1:2] = 0.025 * g
        zy[2:-1:2] = -0.025 * g
        self._line(zx, zy, alpha, 1.6, (200, 120, 20))
        # ghost: the oracle's equilibrium at the current load and tilt
        gx, gy = self._ghost(qst)
        self._line(gx, gy, alpha, 5.0, (190, 205, 235))
        # rod: inside part and outside shape
        self._line([x_end, 0.0], [0.0, 0.0], alpha, 4.0, (30, 50, 120))
        if y_state is not None:
            M = self._phi.shape[1]
            xs = np.empty(M)
            ys = np.empty(M)
            _model_shape(y_state, self._phi, cfg.model_modes, xs, ys)
        else:
            xs, ys = gx, gy
        self._line(xs, ys, alpha, 3.0, (30, 50, 120))
        # load arrow at the tip (vertical in the picture), length ~ p
        p = float(episode_row[kernels.E_P])
        tip = (xs[-1], ys[-1])
        ca, sa = math.cos(alpha), math.sin(alpha)
        Lp = 0.35 * p  # the arrows' lengths in lbar (they scale), heads in pixels
        h = 0.05 * g
        ax = [tip[0], tip[0] - Lp * ca]
        ay = [tip[1], tip[1] + Lp * sa]
        self._line(ax, ay, alpha, 2.5, (210, 30, 30))
        hx = [ax[1] + h * (ca - 0.5 * sa), ax[1], ax[1] + h * (ca + 0.5 * sa)]
        hy = [ay[1] + h * (-sa - 0.5 * ca), ay[1], ay[1] + h * (-sa + 0.5 * ca)]
        self._line(hx, hy, alpha, 2.5, (210, 30, 30))
        # configurational force at the exit, outward along the sleeve axis
        if y_state is not None:
            N = cfg.model_modes
            j = np.arange(1, N + 1)
            m_exit = float(np.dot(y_state[1:N + 1], np.sqrt(2 * j - 1) * (-1.0) ** (j - 1))
                           / (1.0 - l_in))
        else:
            m_exit = float(qst[qs.QS_KAPPA])
        fc = 0.5 * m_exit * m_exit / cfg.k_hat
        if fc > 1e-4:
            Lf = min(4.0 * fc, 0.8)
            self._line([0.0, Lf], [-0.07 * g, -0.07 * g], alpha, 2.5, (20, 160, 60))
            self._line([Lf - 0.04 * g, Lf, Lf - 0.04 * g], [-0.05 * g, -0.07 * g, -0.09 * g],
                       alpha, 2.5, (20, 160, 60))
        # load bar (top left): p / p_max
        frac = min(max(p / max(float(consts_row[kernels.C_P_MAX]), 1e-9), 0.0), 1.0)
        img[8:16, 8:8 + int(150 * frac)] = (210, 30, 30)
        img[8:16, 8 + int(150 * frac):158] = (235, 235, 235)
        return img.copy()

    def show(self, frame):
        """Show ``frame`` in a matplotlib window (human mode); ``RuntimeError`` under a
        non-interactive backend (no display), checked at the first frame."""
        if self._fig is None:
            _check_interactive_backend()
        import matplotlib.pyplot as plt

        if self._fig is None:
            plt.ion()
            self._fig, ax = plt.subplots()
            ax.axis("off")
            self._im = ax.imshow(frame)
        else:
            self._im.set_data(frame)
        self._fig.canvas.draw_idle()
        plt.pause(0.001)

    def close(self):
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None
