"""Physical parameters of the rod-sleeve system (paper Sec. II, Fig. 1).

The project works internally in the units of the paper's nondimensionalisation:
lengths in ``lbar`` (the unloaded outside length), forces in ``B / lbar**2``, time in
``T0 = lbar**2 sqrt(gamma / B)`` and energies in ``B / lbar``. In those units the rod has
``B = gamma = lbar = 1``, the spring stiffness is ``k_hat = k lbar**3 / B = 27 pi**2 q / 16``
and a dimensionless load ``p = P / (k lbar)`` is the force ``p * k_hat``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .validation import check_real

__all__ = ["RodSleeveParameters", "spring_stiffness_from_q", "q_from_spring_stiffness"]

#: ``q = Q_FACTOR * k lbar**3 / B`` (paper Eq. for ``q``, below Eq. cubica's heading).
Q_FACTOR = 16.0 / (27.0 * math.pi**2)


def spring_stiffness_from_q(q: float) -> float:
    """Dimensionless spring stiffness ``k lbar^3 / B = 27 pi^2 q / 16``."""
    return q / Q_FACTOR


def q_from_spring_stiffness(k_hat: float) -> float:
    """Stiffness ratio ``q = 16 k lbar^3 / (27 pi^2 B)`` from ``k_hat = k lbar^3 / B``."""
    return Q_FACTOR * k_hat


@dataclass(frozen=True)
class RodSleeveParameters:
    """The elastic rod, the sleeve and the spring, in SI units.

    Attributes
    ----------
    bending_stiffness : float
        ``B`` [N m^2], > 0.
    spring_stiffness : float
        ``k`` [N/m] of the axial spring at the inner end, > 0.
    outside_length : float
        ``lbar`` [m], the length outside the sleeve in the unloaded state, > 0.
    inside_length : float
        ``lhat`` [m], the length inside the sleeve in the unloaded state, >= 0. It matters for
        dynamics only (the mass of the inside part moves with the exit).
    mass_density : float
        ``gamma`` [kg/m], mass per unit length, > 0.
    tilt : float
        ``alpha`` [rad], the tilt of the sleeve axis from the load line, in [0, pi/2).

    Derived values (``q``, ``T0``, ``Omega``, ...) are properties, never stored.
    """

    bending_stiffness: float
    spring_stiffness: float
    outside_length: float
    inside_length: float
    mass_density: float
    tilt: float = 0.0

    def __post_init__(self):
        object.__setattr__(
            self, "bending_stiffness",
            check_real("bending_stiffness", self.bending_stiffness, 0.0, low_open=True, unit="N m^2"),
        )
        object.__setattr__(
            self, "spring_stiffness",
            check_real("spring_stiffness", self.spring_stiffness, 0.0, low_open=True, unit="N/m"),
        )
        object.__setattr__(
            self, "outside_length",
            check_real("outside_length", self.outside_length, 0.0, low_open=True, unit="m"),
        )
        object.__setattr__(
            self, "inside_length", check_real("inside_length", self.inside_length, 0.0, unit="m")
        )
        object.__setattr__(
            self, "mass_density",
            check_real("mass_density", self.mass_density, 0.0, low_open=True, unit="kg/m"),
        )
        object.__setattr__(
            self, "tilt", check_real("tilt", self.tilt, 0.0, math.pi / 2, high_open=True, unit="rad")
        )

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_dimensionless(cls, q: float, alpha: float = 0.0, lhat: float = 0.5) -> "RodSleeveParameters":
        """Build the system in the project's units (``B = gamma = lbar = 1``).

        Parameters
        ----------
        q : float
            Stiffness ratio ``16 k lbar^3 / (27 pi^2 B)``, > 0.
        alpha : float
            Tilt [rad], in [0, pi/2).
        lhat : float
            Inside length over outside length, ``lhat / lbar`` >= 0.
        """
        q = check_real("q", q, 0.0, low_open=True)
        alpha = check_real("alpha", alpha, 0.0, math.pi / 2, high_open=True, unit="rad")
        lhat = check_real("lhat", lhat, 0.0)
        return cls(
            bending_stiffness=1.0,
            spring_stiffness=spring_stiffness_from_q(q),
            outside_length=1.0,
            inside_length=lhat,
            mass_density=1.0,
            tilt=alpha,
        )

    @classmethod
    def prototype(cls, outside_length: float = 0.47, tilt_deg: float = 12.0,
                  inside_length: float | None = None) -> "RodSleeveParameters":
        """The paper's prototype (Sec. III.C): C62 steel strip 25 mm x 2 mm in a sleeve.

        ``B = 2.70 N m^2``, ``k = 225 N/m``, ``lbar = 0.47 m`` (q = 0.52, the alpha = 12 deg
        experiment of Fig. 3) or ``0.45 m`` (q = 0.45, Fig. 8); ``gamma = 7850 kg/m^3 x 25 mm x
        2 mm = 0.3925 kg/m``. The paper does not give the inside length; the default here is
        ``lbar / 2`` (the project's default ``lhat / lbar = 0.5``).
        """
        lbar = check_real("outside_length", outside_length, 0.0, low_open=True, unit="m")
        tilt_deg = check_real("tilt_deg", tilt_deg, 0.0, 90.0, high_open=True, unit="deg")
        return cls(
            bending_stiffness=2.70,
            spring_stiffness=225.0,
            outside_length=lbar,
            inside_length=0.5 * lbar if inside_length is None else inside_length,
            mass_density=7850.0 * 0.025 * 0.002,
            tilt=math.radians(tilt_deg),
        )

    def with_tilt(self, alpha: float) -> "RodSleeveParameters":
        """A copy with another tilt [rad]."""
        return replace(self, tilt=alpha)

    # ------------------------------------------------------------------ derived values
    @property
    def q(self) -> float:
        """Stiffness ratio ``q = 16 k lbar^3 / (27 pi^2 B)`` (dimensionless)."""
        return Q_FACTOR * self.spring_stiffness_dimensionless

    @property
    def spring_stiffness_dimensionless(self) -> float:
        """``k_hat = k lbar^3 / B`` (dimensionless)."""
        return self.spring_stiffness * self.outside_length**3 / self.bending_stiffness

    @property
    def lhat(self) -> float:
        """Inside length in units of the outside length, ``lhat / lbar``."""
        return self.inside_length / self.outside_length

    @property
    def alpha(self) -> float:
        """Tilt [rad] (alias of :attr:`tilt`, the paper's symbol)."""
        return self.tilt

    @property
    def T0(self) -> float:
        """Time scale ``T0 = lbar^2 sqrt(gamma / B)`` [s]."""
        return self.outside_length**2 * math.sqrt(self.mass_density / self.bending_stiffness)

    @property
    def Omega(self) -> float:
        """Frequency scale ``Omega = 2 pi / T0`` [rad/s] (paper, caption of Fig. 6)."""
        return 2.0 * math.pi / self.T0

    @property
    def force_scale(self) -> float:
        """``k lbar`` [N]: the load with ``p = 1``."""
        return self.spring_stiffness * self.outside_length

    @property
    def full_insertion_load(self) -> float:
        """``p = 1 / cos(alpha)``: the load at which the rod is fully inserted."""
        return 1.0 / math.cos(self.tilt)

    def p_from_force(self, force: float) -> float:
        """Dimensionless load ``p = P / (k lbar)`` from a dead load ``P`` [N]."""
        return check_real("force", force, 0.0, unit="N") / self.force_scale

    def force_from_p(self, p: float) -> float:
        """Dead load ``P = p k lbar`` [N]."""
        return check_real("p", p, 0.0) * self.force_scale
