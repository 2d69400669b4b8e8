"""The worm's keywords: their ranges, and the pure function resolving them into the worm's
parameters and actuation (``worm_config``), with the maps between actions and physical
controls that ``WormBody`` steps and agents read.

An action of ``n_actions`` entries in ``[-1, 1]`` (``action_layout``): in moments mode the
``n - 1`` bending moments of the interior nodes, head to tail, ``M_i = max_moment a``; in
wave mode the 3 wave parameters (amplitude, frequency, wave number). With
``friction_control`` (lifting) they are followed by the ``n + 1`` friction multipliers of
the nodes, head to tail, ``m_i = min_friction + (1 - min_friction) (a + 1) / 2``, raised
to ``FRICTION_FLOOR``. ``moments_of``, ``friction_of`` and ``actions_of`` are these maps,
written once.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from crawl_env.bodies.base import ActionBlock, refined
from crawl_env.physics.checks import (
    POSITIVE,
    SCALE,
    Choice,
    Flag,
    Real,
    check_ranges,
    check_real,
)
from crawl_env.physics.friction import FRICTION_PRESETS, resolve_friction
from crawl_env.physics.substrate import Substrate, SubstrateKeyword, keyword_substrate
from crawl_env.physics.worm.step import PARAM_RANGES, WormParams

ACTION_MODES = ("moments", "wave")
DEFAULT_RESET_NOISE = 1e-3  # body lengths, or a tenth of a segment if that is smaller
FRICTION_FLOOR = 1e-3  # a lifted node keeps this much friction: the step stays well posed
_P = WormParams  # the physics' defaults, read once below

WORM_RANGES = {  # every keyword of worm_config; the physical ones are WormParams' own
    "n_segments": PARAM_RANGES["n_segments"],
    "length": PARAM_RANGES["length"],
    "stretch_stiffness": PARAM_RANGES["stretch_stiffness"],
    "bend_stiffness": PARAM_RANGES["bend_stiffness"],
    "friction": Choice(tuple(FRICTION_PRESETS), ignore_case=True),
    "mu_t": dataclasses.replace(PARAM_RANGES["mu_t"], optional=True),  # None: the preset's
    "mu_n": dataclasses.replace(PARAM_RANGES["mu_n"], optional=True),
    "max_moment": POSITIVE,
    "dt": PARAM_RANGES["dt"],
    "action_mode": Choice(ACTION_MODES),
    "omega_max": Real(0.0, SCALE, low_open=True, optional=True),  # and <= pi / dt
    "k_max": Real(0.0, SCALE, low_open=True, optional=True),  # and <= pi n / L
    "wave_time_constant": Real(0.0, SCALE),
    "reset_noise_scale": Real(0.0, 0.1, optional=True),  # and <= a tenth of a segment
    "n_substeps": PARAM_RANGES["n_substeps"],
    "newton_tol": PARAM_RANGES["newton_tol"],
    "friction_control": Flag(),
    "min_friction": Real(0.0, 1.0),
    "substrate": SubstrateKeyword(),  # None, a preset name, a dict or a Substrate
}


@dataclass(frozen=True)
class WormConfig:
    """A worm's keywords resolved and validated (``worm_config``): its physics (``params``)
    and how an action drives it. Every field is a keyword's value after its default;
    derived quantities are properties."""

    params: WormParams
    max_moment: float  # the moment of a unit action
    action_mode: str  # "moments" or "wave"
    omega_max: float  # wave mode: top frequency, rad/s
    k_max: float  # wave mode: top wave number, rad/L
    wave_time_constant: float  # wave mode: the wave's lag behind the action, s
    reset_noise_scale: float  # body lengths
    friction_control: bool  # actions also set every node's friction (lifting)
    min_friction: float  # the multiplier of a fully lifted node
    substrate: Substrate  # the ground (flat, uniform by default)

    @property
    def n_substeps(self) -> int:
        return self.params.n_substeps

    @property
    def ground_is_drawn(self) -> bool:
        """Whether each episode draws its own ground (``WormTerrain-v0``): the worm then has
        no one ``substrate`` an open-loop gait could be optimised on."""
        return False

    @property
    def anisotropy(self) -> float:
        """``K = mu_n / mu_t``."""
        return self.params.anisotropy

    @cached_property  # read by every step: computed once
    def n_moments(self) -> int:
        """Bending moments, one per interior node: ``n_segments - 1``."""
        return self.params.n_segments - 1

    @cached_property
    def n_drive(self) -> int:
        """The entries of an action that drive the body: the moments, or the wave's 3."""
        return self.n_moments if self.action_mode == "moments" else 3

    @property
    def n_actions(self) -> int:
        return self.n_drive + (self.params.n_nodes if self.friction_control else 0)

    @property
    def action_layout(self) -> tuple[ActionBlock, ...]:
        """The moments (or the wave) and, when lifting, the node frictions."""
        if self.action_mode == "moments":
            drive = ActionBlock("moment", "interior node", 0, self.n_drive, first=1)
        else:
            drive = ActionBlock("wave", "wave parameter", 0, self.n_drive)
        if not self.friction_control:
            return (drive,)
        return drive, ActionBlock("friction", "node", self.n_drive, self.n_actions)

    @property
    def lift_floor(self) -> float | None:
        """The lowest friction multiplier an action can set (``min_friction``, at least
        ``FRICTION_FLOOR``), or None for a worm that does not lift."""
        return max(self.min_friction, FRICTION_FLOOR) if self.friction_control else None

    @property
    def wave_alpha(self) -> float:
        """Wave mode: the fraction of the gap to the action the wave closes in one ``dt``
        (the lag integrated exactly; 1 without a lag)."""
        if self.wave_time_constant == 0:
            return 1.0
        return -math.expm1(-self.params.dt / self.wave_time_constant)

    def moments_of(self, actions: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Moments mode: the moments ``(..., n - 1)`` that actions ``(..., n_actions)`` set."""
        return np.multiply(actions[..., : self.n_moments], self.max_moment, out=out)

    def friction_of(self, actions: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Lifting: the node multipliers ``(..., n + 1)`` that actions set (floored)."""
        lift = actions[..., self.n_drive :]
        multipliers = self.min_friction + (1.0 - self.min_friction) * 0.5 * (lift + 1.0)
        return np.maximum(multipliers, FRICTION_FLOOR, out=out)

    def actions_of(self, moments: np.ndarray, friction: np.ndarray | None = None) -> np.ndarray:
        """Moments mode: the actions that set ``moments: (..., n - 1)`` and, when lifting,
        the multipliers ``friction: (..., n + 1)`` (in ``[min_friction, 1]``); the inverse
        of ``moments_of`` and ``friction_of``."""
        parts = [np.asarray(moments) / self.max_moment]
        if self.friction_control:
            span = 1.0 - self.min_friction
            lift = 2.0 * (np.asarray(friction) - self.min_friction) / span - 1.0 if span else 1.0
            parts.append(np.broadcast_to(lift, (*parts[0].shape[:-1], self.params.n_nodes)))
        return np.concatenate(parts, axis=-1)

    def split(self, controls: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """``(drive, friction)`` of entries laid out as actions, ``(..., n_actions)``
        (actions, or the physical controls they map to); friction None without lifting."""
        if not self.friction_control:
            return controls, None
        return controls[..., : self.n_drive], controls[..., self.n_drive :]

    def control_bounds(self) -> np.ndarray:
        """Moments mode: ``(n_actions, 2)`` physical bounds of each entry, ``+-max_moment``
        for the moments, ``[lift_floor, 1]`` for the multipliers."""
        bounds = [(-self.max_moment, self.max_moment)] * self.n_moments
        if self.friction_control:
            bounds += [(self.lift_floor, 1.0)] * self.params.n_nodes
        return np.array(bounds)

    def refined_keywords(self) -> dict:
        """4x the substeps and a 100x tighter Newton tolerance (``bodies.base.refined``)."""
        return refined(self.params.n_substeps, self.params.newton_tol)


def worm_config(
    n_segments: int = _P.n_segments,
    length: float = _P.length,
    stretch_stiffness: float = _P.stretch_stiffness,
    bend_stiffness: float = _P.bend_stiffness,
    friction: str = "paper",
    mu_t: float | None = None,
    mu_n: float | None = None,
    max_moment: float = 1.0,
    dt: float = _P.dt,
    action_mode: str = "moments",
    omega_max: float | None = None,
    k_max: float | None = None,
    wave_time_constant: float = 0.5,
    reset_noise_scale: float | None = None,
    n_substeps: int = _P.n_substeps,
    newton_tol: float = _P.newton_tol,
    friction_control: bool = False,
    min_friction: float = 0.0,
    substrate=None,
) -> WormConfig:
    """The worm's keywords (each an argument of its envs, see ``WormEnv``) checked against
    ``WORM_RANGES`` and each other, resolved: the friction preset into ``mu_t, mu_n``, the
    wave's limits (default: the Nyquist limits of ``dt`` and of the grid), the reset noise
    (default ``min(1e-3, 0.1 / n)`` body lengths), the substrate (``physics.substrate.
    as_substrate``: None, a preset name, a dict ``{"friction": ..., "surface": ...}`` or a
    ``Substrate``) into a ``Substrate``."""
    check_ranges(WORM_RANGES, locals())
    mu_t, mu_n = resolve_friction(friction, mu_t, mu_n)
    params = WormParams(
        n_segments=n_segments,
        length=length,
        stretch_stiffness=stretch_stiffness,
        bend_stiffness=bend_stiffness,
        mu_t=mu_t,
        mu_n=mu_n,
        dt=dt,
        n_substeps=n_substeps,
        newton_tol=newton_tol,
    )
    nyquist_omega, nyquist_k = math.pi / params.dt, math.pi * n_segments / length
    omega_max = nyquist_omega if omega_max is None else omega_max
    k_max = nyquist_k if k_max is None else k_max
    check_real("omega_max", omega_max, low=0.0, high=nyquist_omega, low_open=True)
    check_real("k_max", k_max, low=0.0, high=nyquist_k, low_open=True)
    segment = 1.0 / n_segments  # in body lengths
    if reset_noise_scale is None:
        reset_noise_scale = min(DEFAULT_RESET_NOISE, 0.1 * segment)
    check_real("reset_noise_scale", reset_noise_scale, low=0.0, high=0.1 * segment)
    return WormConfig(
        params=params,
        max_moment=float(max_moment),
        action_mode=action_mode,
        omega_max=float(omega_max),
        k_max=float(k_max),
        wave_time_constant=float(wave_time_constant),
        reset_noise_scale=float(reset_noise_scale),
        friction_control=bool(friction_control),
        min_friction=float(min_friction),
        # ground the worm's nodes resolve (``Substrate.check_resolution``)
        substrate=keyword_substrate("substrate", substrate, params.rest_length, params.length),
    )
