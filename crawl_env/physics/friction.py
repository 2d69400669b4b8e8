"""Anisotropic viscous friction laws and the presets shipped with crawl_env.

A slender body on a viscous substrate feels ``f = -(mu_t t t^T + mu_n n n^T) v`` per node:
``mu_t`` resists sliding along the body's tangent ``t`` and ``mu_n`` sliding across it.
The anisotropy ratio is ``K = mu_n / mu_t``; ``K = 1`` is isotropic friction, under which
no actuation can move the friction-weighted centroid.

Presets keep ``mu_n = 1`` and set ``mu_t = 1 / K``:

=============  =====  ==========================================================
preset         K      source
=============  =====  ==========================================================
``isotropic``  1      the null case of the paper's theorem
``paper``      10     Munoz, Condamin & Doste, Example 2 (``mu_n = 10 mu_t = 1``)
``agar``       40     C. elegans crawling on agar (Boyle, Berri & Cohen 2012)
``water``      1.5    C. elegans swimming in water (Boyle, Berri & Cohen 2012)
=============  =====  ==========================================================
"""

from __future__ import annotations

from crawl_env.physics.checks import check_positive

FRICTION_PRESETS: dict[str, tuple[float, float]] = {
    "isotropic": (1.0, 1.0),
    "paper": (0.1, 1.0),
    "agar": (1.0 / 40.0, 1.0),
    "water": (1.0 / 1.5, 1.0),
}


def resolve_friction(
    friction: str = "paper", mu_t: float | None = None, mu_n: float | None = None
) -> tuple[float, float]:
    """Return ``(mu_t, mu_n)`` from a preset name (any case), explicit values overriding it.

    >>> resolve_friction("paper")
    (0.1, 1.0)
    >>> resolve_friction("Agar") == resolve_friction("agar")
    True
    >>> resolve_friction("paper", mu_t=0.5)
    (0.5, 1.0)
    """
    if not isinstance(friction, str) or friction.lower() not in FRICTION_PRESETS:
        raise ValueError(f"friction must be one of {sorted(FRICTION_PRESETS)}, got {friction!r}")
    preset_t, preset_n = FRICTION_PRESETS[friction.lower()]
    mu_t = preset_t if mu_t is None else check_positive("mu_t", mu_t)
    mu_n = preset_n if mu_n is None else check_positive("mu_n", mu_n)
    return mu_t, mu_n
