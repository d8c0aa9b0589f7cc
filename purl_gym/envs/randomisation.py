"""Domain randomisation of the PURL-II environments: dynamics drawn at reset, observation noise.

All draws come from the env's seeded ``np_random``, in a fixed order, so ``reset(seed=...)``
stays deterministic with randomisation on.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from purl_gym.sim import Simulation
from purl_gym.validation import real_number, real_pair

__all__ = ["FRICTION_LIMITS", "MASS_SCALE_LIMITS", "NOISE_LIMIT", "WHEEL_RADIUS_ERROR_LIMIT",
           "DynamicsRandomisation", "ObservationNoise"]

_VIRTUAL_MASS = 0.02
"""Links at or below this mass (kg) are the virtual planar links and the tool frame: never
randomised."""


FRICTION_LIMITS = (0.01, 10.0)
"""Lateral friction coefficients a range may draw from: dry contacts of real surfaces lie in
0.05 (ice) to about 1.5 (rubber on concrete); below 0.01 the wheels cannot drive, above 10
PyBullet's contacts stick rather than rub."""
MASS_SCALE_LIMITS = (0.1, 10.0)
"""Factors a mass scale may draw from: an order of magnitude either way of the nominal masses
(:mod:`purl_gym.parameters`), for which the motors' effort limits are sized; beyond it the lift
and arm cannot hold their own links, and link mass ratios beyond ~100 make PyBullet's solver
unstable."""
WHEEL_RADIUS_ERROR_LIMIT = 0.5
"""``wheel_radius_error`` stays below it: a wheel of half the nominal radius or less."""
NOISE_LIMIT = 1.0
"""Largest standard deviation of observation noise, in each field's units (m, rad, m/s,
rad/s): more swamps every field (the arm's links are 0.1-1 m, its joint ranges a few rad)."""


def _check_range(name: str, value: Sequence[float] | None, limits: tuple[float, float],
                 why: str) -> tuple[float, float] | None:
    return None if value is None else real_pair(value, name, *limits, why)


class DynamicsRandomisation:
    """Friction, masses and the wheel radius, drawn anew at every reset.

    Parameters
    ----------
    friction_range
        ``(low, high)`` within :data:`FRICTION_LIMITS`: the lateral friction of the floor and
        tables, and separately that of the cube, drawn uniformly from it. ``None``: off.
    mass_scale_range
        ``(low, high)`` within :data:`MASS_SCALE_LIMITS`: every robot link's mass and inertia
        and the cube's multiplied by factors drawn independently from it. ``None``: off.
    wheel_radius_error
        ``e`` in ``[0, 0.5)``: the simulated wheel radius is ``r (1 + u)``, ``u`` uniform in
        ``[-e, e]``, while controllers and action scaling keep the nominal ``r``. 0: off.
    """

    def __init__(self, friction_range: Sequence[float] | None = None,
                 mass_scale_range: Sequence[float] | None = None,
                 wheel_radius_error: float = 0.0) -> None:
        self.friction_range = _check_range("friction_range", friction_range, FRICTION_LIMITS,
                                           "a friction coefficient of real surfaces")
        self.mass_scale_range = _check_range("mass_scale_range", mass_scale_range,
                                             MASS_SCALE_LIMITS,
                                             "a physically meaningful scale of the links' masses")
        self.wheel_radius_error = real_number(wheel_radius_error, "wheel_radius_error", 0.0,
                                              WHEEL_RADIUS_ERROR_LIMIT,
                                              "a fraction of the nominal wheel radius",
                                              open_high=True)
        self._links: list[tuple[int, int, float, tuple[float, float, float]]] = []
        self._surfaces: list[int] = []
        self._object: int | None = None

    def record_nominal(self, sim: Simulation, bodies: Sequence[int], surfaces: Sequence[int],
                       obj: int | None) -> None:
        """Remember the nominal dynamics of a freshly built world: the links of ``bodies``
        (robot and cube), the ``surfaces`` (floor, tables) and the cube ``obj``."""
        self._links = []
        for body in bodies:
            for link in sim.links(body):
                mass, inertia = sim.mass_and_inertia(body, link)
                if mass > _VIRTUAL_MASS:
                    self._links.append((body, link, mass, inertia))
        self._surfaces, self._object = list(surfaces), obj

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """One episode's draws: ``ground_friction``, ``object_friction``, ``mass_scales``,
        ``wheel_radius_factor`` (only those that are on)."""
        draws: dict[str, Any] = {}
        if self.friction_range is not None:
            draws["ground_friction"] = float(rng.uniform(*self.friction_range))
            draws["object_friction"] = float(rng.uniform(*self.friction_range))
        if self.mass_scale_range is not None:
            draws["mass_scales"] = rng.uniform(*self.mass_scale_range, size=len(self._links))
        if self.wheel_radius_error > 0:
            draws["wheel_radius_factor"] = 1.0 + float(rng.uniform(-self.wheel_radius_error,
                                                                   self.wheel_radius_error))
        return draws

    def apply(self, sim: Simulation, draws: Mapping[str, Any]) -> None:
        """Set the drawn masses and frictions (the wheel radius is the world's own)."""
        if self.mass_scale_range is not None:
            for (body, link, mass, inertia), k in zip(self._links, draws["mass_scales"], strict=True):
                sim.change_dynamics(body, link, mass=mass * k,
                                    localInertiaDiagonal=[v * k for v in inertia])
        if self.friction_range is not None:
            for body in self._surfaces:
                sim.change_dynamics(body, -1, lateralFriction=draws["ground_friction"])
            if self._object is not None:
                sim.change_dynamics(self._object, -1, lateralFriction=draws["object_friction"])


def _std(value: Any, name: str) -> float:
    """A standard deviation of ``observation_noise``: a real number in ``[0, NOISE_LIMIT]``."""
    return real_number(value, name, 0.0, NOISE_LIMIT, "a noise level in the field's units")


class ObservationNoise:
    """Gaussian noise on ``observation`` (not on the goals), in each field's units.

    Parameters
    ----------
    observation_noise
        A standard deviation for every entry, or a mapping field name -> std, each in
        ``[0, NOISE_LIMIT]``. 0: off.
    slices
        Where each field lies in the observation vector.
    """

    def __init__(self, observation_noise: float | Mapping[str, float],
                 slices: Mapping[str, slice]) -> None:
        size = max(s.stop for s in slices.values())
        std = np.zeros(size)
        if isinstance(observation_noise, Mapping):
            for name, value in observation_noise.items():
                if name not in slices:
                    raise ValueError(f"observation_noise names unknown field {name!r}; "
                                     f"fields: {tuple(slices)}")
                std[slices[name]] = _std(value, f"observation_noise[{name!r}]")
        else:
            std[:] = _std(observation_noise, "observation_noise")
        self.std = std
        self.active = bool(np.any(std > 0))

    def __call__(self, raw: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``raw`` with noise drawn from ``rng`` (``raw`` itself when the noise is off)."""
        if not self.active:
            return raw
        return raw + rng.normal(0.0, 1.0, raw.shape) * self.std
