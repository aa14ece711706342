"""Physical-consistency checks of rigid-body inertial parameters."""

from __future__ import annotations

import warnings

import numpy as np

from joulepath.errors import ModelError

#: Densest material a robot link is plausibly made of (steel) [kg/m^3].
MAX_DENSITY = 7850.0


class ImplausibleInertiaWarning(UserWarning):
    """Inertial parameters that are consistent but physically implausible."""


def check_inertial(name: str, mass: float, com: np.ndarray, inertia: np.ndarray,
                   *, plausibility: bool = True) -> None:
    """Check one body's inertial parameters.

    Hard checks (raise): finite values, mass > 0, symmetric inertia about the centre of
    mass with positive eigenvalues that satisfy the triangle inequalities
    I_a + I_b >= I_c (true of every real mass distribution).

    Soft check (warn): a body of mass m cannot have a smaller sum of principal moments
    than a ball of the densest plausible material (steel), i.e.
    tr(I) >= 6/5 · m · r² with r = (3m / (4π ρ_max))^(1/3). The inertias printed in the
    thesis (eq. 3.12–3.14) fail this by three orders of magnitude.

    Args:
        name: body name, quoted in messages.
        mass: [kg].
        com: centre of mass, shape (3,) [m].
        inertia: rotational inertia about the centre of mass, shape (3, 3) [kg·m²].
        plausibility: also run the soft (warning) check.

    Raises:
        ModelError: a hard check fails.
    """
    com = np.asarray(com, dtype=float)
    inertia = np.asarray(inertia, dtype=float)
    if not (np.isfinite(mass) and np.all(np.isfinite(com)) and np.all(np.isfinite(inertia))):
        raise ModelError("inertial parameters contain NaN or inf", link=name)
    if mass <= 0:
        raise ModelError(
            f"mass {mass:.6g} kg is not positive (a missing <inertial> or a typo?)", link=name
        )
    if not np.allclose(inertia, inertia.T, atol=1e-9 * max(1.0, np.abs(inertia).max())):
        raise ModelError("inertia tensor is not symmetric", link=name)
    eig = np.linalg.eigvalsh(inertia)
    scale = max(float(np.abs(eig).max()), 1e-300)
    if eig[0] <= -1e-12 * scale:
        raise ModelError(
            f"inertia tensor is not positive semi-definite (eigenvalues {eig.round(9)} kg·m²)",
            link=name,
        )
    a, b, c = eig
    if a + b < c * (1 - 1e-9) - 1e-15:
        raise ModelError(
            f"principal moments {eig.round(9)} kg·m² violate the triangle inequality "
            "I1 + I2 >= I3: no mass distribution has them",
            link=name,
        )
    if not plausibility:
        return
    r_ball = (3.0 * mass / (4.0 * np.pi * MAX_DENSITY)) ** (1.0 / 3.0)
    tr_min = 1.2 * mass * r_ball**2
    if float(np.trace(inertia)) < tr_min:
        warnings.warn(
            f"link '{name}': inertia trace {np.trace(inertia):.3g} kg·m² is below "
            f"{tr_min:.3g} kg·m², the least a {mass:.4g} kg body of steel can have: "
            "implausible inertial data (units?)",
            ImplausibleInertiaWarning,
            stacklevel=3,
        )


class LinkInertial:
    """Mass, centre of mass and inertia of one link, in a stated frame.

    Args:
        mass: [kg].
        com: centre of mass, (3,) [m], in the link's frame.
        inertia: rotational inertia about the centre of mass in the link frame's axes,
            (3, 3) [kg·m²].
    """

    __slots__ = ("mass", "com", "inertia")

    def __init__(self, mass: float, com: np.ndarray | list[float],
                 inertia: np.ndarray | list[list[float]]) -> None:
        self.mass = float(mass)
        self.com = np.array(com, dtype=float).reshape(3)
        self.inertia = np.array(inertia, dtype=float).reshape(3, 3)

    def __repr__(self) -> str:
        return f"LinkInertial(mass={self.mass:.4g}, com={self.com.round(4).tolist()})"
