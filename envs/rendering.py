"""Pictures of the rod-sleeve scene: a numba rasterizer (no matplotlib, well under 1 ms/frame).

The frame is drawn in the lab frame, with the dead load pointing down: the sleeve axis
``e_x`` maps to ``(-sin alpha, cos alpha)`` and ``e_y`` to ``(-cos alpha, -sin alpha)``, so
that ``P (-cos alpha, sin alpha)`` is vertical. Shown: the sleeve (grey walls), the part of
the rod inside it and the axial spring (zigzag) at its inner end, the rod outside (dark
blue; the model's shape, or the quasi-static one), the oracle's quasi-static equilibrium at
the current load and tilt as a ghost (light), the load arrow at the tip (red, length
``p``), the configurational force ``F_c = M^2/(2B)`` at the exit (green, along the sleeve
axis outward, length ``F_c / (k lbar)`` times 4), and a bar for the load.

``human`` mode shows the frames with matplotlib (imported lazily).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dynamics import quasistatic as qs

from . import _kernels as kernels

__all__ = ["Renderer", "draw_polyline"]

SIZE = 400
_SCALE = 118.0        # pixels per lbar
_EXIT_PX = (200.0, 150.0)
_N_SHAPE = 24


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
def _to_px(x, y, alpha, out_x, out_y):
    """Sleeve-frame points to pixels (load pointing down the image)."""
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    for i in range(x.shape[0]):
        X = -sa * x[i] - ca * y[i]
        Y = ca * x[i] - sa * y[i]
        out_x[i] = _EXIT_PX[0] + _SCALE * X
        out_y[i] = _EXIT_PX[1] - _SCALE * Y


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
        # the outside part, drawn from the exit; an ejected or fully inserted end state
        # (l_eq outside (-lhat, 1)) has no oracle shape: a straight stub is drawn there
        l_eq = min(max(l_eq, -cfg.lhat), 1.0)
        x = y = None
        if th > 0.0 and p > 0.0 and -cfg.lhat < l_eq < 1.0:
            eq = Equilibrium(cfg.q, a, p, cfg.lhat, th, l_eq, float(q_state[qs.QS_U1]),
                             float(q_state[qs.QS_U2]), float(q_state[qs.QS_KAPPA]), 0.0, "low")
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
        _to_px(np.asarray(x, float), np.asarray(y, float), alpha, px, py)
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
        depth = lhat + 1.15
        w = 0.035
        self._line([0.0, -depth], [w, w], alpha, 3.0, (120, 120, 120))
        self._line([0.0, -depth], [-w, -w], alpha, 3.0, (120, 120, 120))
        self._line([-depth, -depth], [-w, w], alpha, 4.0, (80, 80, 80))
        # spring: zigzag from the seat to the inner end of the rod
        x_end = -(l_in + lhat)
        n_z = 12
        zx = np.linspace(-depth, x_end, 2 * n_z + 1)
        zy = np.zeros_like(zx)
        zy[1:-1:2] = 0.025
        zy[2:-1:2] = -0.025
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
        Lp = 0.35 * p
        ax = [tip[0], tip[0] - Lp * ca]
        ay = [tip[1], tip[1] + Lp * sa]
        self._line(ax, ay, alpha, 2.5, (210, 30, 30))
        hx = [ax[1] + 0.05 * (ca - 0.5 * sa), ax[1], ax[1] + 0.05 * (ca + 0.5 * sa)]
        hy = [ay[1] + 0.05 * (-sa - 0.5 * ca), ay[1], ay[1] + 0.05 * (-sa + 0.5 * ca)]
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
            self._line([0.0, Lf], [-0.07, -0.07], alpha, 2.5, (20, 160, 60))
            self._line([Lf - 0.04, Lf, Lf - 0.04], [-0.05, -0.07, -0.09], alpha, 2.5,
                       (20, 160, 60))
        # load bar (top left): p / p_max
        frac = min(max(p / max(float(consts_row[kernels.C_P_MAX]), 1e-9), 0.0), 1.0)
        img[8:16, 8:8 + int(150 * frac)] = (210, 30, 30)
        img[8:16, 8 + int(150 * frac):158] = (235, 235, 235)
        return img.copy()

    def show(self, frame):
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
