"""Seeded families of ground, one drawn per episode (``crawl_env/WormTerrain-v0``).

``pick_family(terrain, rng)`` resolves ``"mixed"`` to one of the four families, and
``draw_substrate(family, strength, length, rng)`` draws a ``physics.substrate.Substrate``
of a family from ``rng`` (the env's generator, so an episode's ground is fixed by its seed). Each
family's parameters are drawn uniformly from the ranges below, lengths in body lengths
(scaled by ``length``), amplitudes, contrasts and slopes times ``strength``; directions are
uniform on the circle:

=============  ===========================================================================
``texture``    a seeded smooth random friction texture: contrast 0.2 .. 0.6, wavelength
               0.3 .. 1 L (``Texture``)
``gradient``   a linear friction gradient: 0.2 .. 1 per L (``Gradient``)
``washboard``  corrugated ground: amplitude 0.005 .. 0.02 L, wavelength 0.2 .. 0.5 L
               (``Washboard``)
``hills``      seeded random terrain: amplitude 0.005 .. 0.015 L, wavelength 0.4 .. 1 L
               (``Terrain``)
``mixed``      one of the four, uniformly
=============  ===========================================================================
"""

from __future__ import annotations

import math

import numpy as np

from crawl_env.physics.checks import check_int, check_real
from crawl_env.physics.substrate import SCALE, Gradient, Substrate, Terrain, Texture, Washboard

FAMILIES = ("texture", "gradient", "washboard", "hills")
TERRAINS = ("mixed", *FAMILIES)  # the values of the ``terrain`` keyword
SEEDS = 2**31  # a seeded texture or terrain takes its seed from [0, SEEDS)
WAVELENGTHS = (0.2, 1.0)  # the shortest and the longest wavelength drawn, body lengths


def check_length(length: float) -> None:
    """``ValueError`` naming ``length`` if a family's drawn wavelengths could leave the
    presets' range ``[1e-6, 1e6]`` for a worm of that length."""
    low, high = WAVELENGTHS
    check_real("length", length, low=1.0 / (SCALE * low), high=SCALE / high)


# the fewest segments whose nodes resolve the shortest wavelength drawn (two segments to it,
# the nodes' Nyquist limit: ``Substrate.check_resolution``)
MIN_SEGMENTS = math.ceil(2.0 / WAVELENGTHS[0] - 1e-9)


def check_segments(n_segments: int) -> None:
    """``ValueError`` naming ``n_segments`` if the worm's nodes could not resolve the
    shortest wavelength a family draws (``MIN_SEGMENTS``)."""
    check_int("n_segments", n_segments, MIN_SEGMENTS, 200)


def pick_family(terrain: str, rng: np.random.Generator) -> str:
    """The family of ``FAMILIES`` the ``terrain`` keyword draws from: itself, or for
    ``"mixed"`` one drawn uniformly from ``rng``."""
    if terrain == "mixed":
        return FAMILIES[int(rng.integers(len(FAMILIES)))]
    return terrain


def draw_substrate(family: str, strength: float, length: float, rng: np.random.Generator):
    """A ``Substrate`` of ``family`` (one of ``TERRAINS``) drawn from ``rng``."""
    family = pick_family(family, rng)
    angle = float(rng.uniform(-math.pi, math.pi))
    if family == "texture":
        seed, contrast, wavelength = (
            int(rng.integers(SEEDS)),
            rng.uniform(0.2, 0.6),
            rng.uniform(0.3, 1.0),
        )
        return Substrate(friction=Texture(seed, strength * contrast, wavelength * length))
    if family == "gradient":
        slope = strength * rng.uniform(0.2, 1.0) / length
        return Substrate(friction=Gradient(slope, angle))
    if family == "washboard":
        amplitude, wavelength = rng.uniform(0.005, 0.02), rng.uniform(0.2, 0.5)
        return Substrate(
            surface=Washboard(strength * amplitude * length, wavelength * length, angle)
        )
    seed, amplitude, wavelength = (
        int(rng.integers(SEEDS)),
        rng.uniform(0.005, 0.015),
        rng.uniform(0.4, 1.0),
    )
    return Substrate(surface=Terrain(seed, strength * amplitude * length, wavelength * length))
