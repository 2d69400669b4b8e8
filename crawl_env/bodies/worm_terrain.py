"""The worm on ground drawn per episode (``crawl_env/WormTerrain-v0``): its keywords, and the
body that draws each worm's substrate at its reset and observes what each node feels.

The keywords are the worm's (``worm_config``) without ``substrate``, plus ``terrain`` (the
family drawn from, ``bodies.terrain``) and ``terrain_strength`` (its amplitudes, contrasts
and slopes scaled). Every worm of a batch has its own ground: the batch is stepped one
worm at a time, each on its own packed substrate (bit for bit a single env's step).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, fields

import numpy as np

from crawl_env.bodies.terrain import (
    TERRAINS,
    check_length,
    check_segments,
    draw_substrate,
    pick_family,
)
from crawl_env.bodies.worm import WormBody, resting_start
from crawl_env.bodies.worm_config import WORM_RANGES, WormConfig, worm_config
from crawl_env.physics.checks import Choice, Real, check_ranges
from crawl_env.physics.substrate import Substrate
from crawl_env.physics.worm.ground import FLAT_GROUND, pack
from crawl_env.physics.worm.placement import felt
from crawl_env.physics.worm.step import advance

FELT_MAX = float(np.finfo(np.float32).max)  # a gradient's multiplier grows without bound
WORM_TERRAIN_RANGES = {
    **{name: valid for name, valid in WORM_RANGES.items() if name != "substrate"},
    "terrain": Choice(TERRAINS, ignore_case=True),
    "terrain_strength": Real(0.0, 1.0, low_open=True),
}


@dataclass(frozen=True)
class WormTerrainConfig(WormConfig):
    """A ``WormConfig`` whose ground is drawn per episode: ``substrate`` is the flat ground
    it holds before its first reset, ``terrain`` and ``terrain_strength`` what it draws."""

    terrain: str = "mixed"
    terrain_strength: float = 1.0

    @property
    def ground_is_drawn(self) -> bool:
        return True


def worm_terrain_config(terrain: str = "mixed", terrain_strength: float = 1.0, **keywords):
    """The worm's keywords (``worm_config``'s but ``substrate``) and the terrain's, checked
    against ``WORM_TERRAIN_RANGES`` and resolved (its signature lists them all); ``terrain``
    in any case."""
    terrain = terrain.lower() if isinstance(terrain, str) else terrain
    check_ranges(WORM_TERRAIN_RANGES, {"terrain": terrain, "terrain_strength": terrain_strength})
    if "substrate" in keywords:
        raise TypeError("worm_terrain_config draws its substrate: it takes no substrate keyword")
    base = worm_config(**keywords)
    check_length(base.params.length)
    check_segments(base.params.n_segments)
    values = {f.name: getattr(base, f.name) for f in fields(WormConfig)}
    return WormTerrainConfig(**values, terrain=terrain, terrain_strength=float(terrain_strength))


_WORM_PARAMETERS = [p for name, p in inspect.signature(worm_config).parameters.items()
                    if name != "substrate"]  # fmt: skip
worm_terrain_config.__signature__ = inspect.Signature(
    [*_WORM_PARAMETERS, *list(inspect.signature(worm_terrain_config).parameters.values())[:2]],
    return_annotation=WormTerrainConfig,
)


class WormTerrainBody(WormBody):
    """``num`` worms, each on its own ground drawn at its reset (``bodies.terrain``), each
    observing what its nodes feel (``placement.felt``): after the worm's own tail, the
    friction multiplier ``m(q_i)`` of every node (head to tail), then the ground's slope
    under every node, ``x`` then ``y`` components (``-n_x, -n_y`` of the unit normal)."""

    KEYWORD_RANGES = WORM_TERRAIN_RANGES
    configure = staticmethod(worm_terrain_config)

    def __init__(self, num: int = 1, **keywords):
        super().__init__(num, **keywords)
        nodes = self.params.n_nodes
        self._felt = slice(self.tail_bounds[0].size, self.tail_bounds[0].size + 3 * nodes)
        low = np.concatenate([self.tail_bounds[0], np.zeros(nodes), -np.ones(2 * nodes)])
        high = np.concatenate([self.tail_bounds[1], np.full(nodes, FELT_MAX), np.ones(2 * nodes)])
        self.tail_bounds = (low, high)
        self._substrates: list[Substrate] = [self.substrate] * self.num
        self._grounds = [FLAT_GROUND] * self.num
        self._families = np.full(self.num, "flat", dtype=f"<U{max(map(len, TERRAINS))}")

    def substrate_of(self, index: int) -> Substrate:
        return self._substrates[index]

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Draw worm ``index``'s ground from ``rng``, then reset it on that ground."""
        config = self.config
        family = pick_family(config.terrain, rng)
        substrate = draw_substrate(family, config.terrain_strength, self.params.length, rng)
        self._substrates[index], self._grounds[index] = substrate, pack(substrate)
        self._families[index] = family
        self._start = resting_start(self.params, substrate)
        super().reset(index, rng)

    def info(self, index: int | None = None) -> dict:
        """The worm's diagnostics and ``terrain``: the family its ground was drawn from
        (``"flat"`` before its first reset)."""
        terrain = self._families.copy() if index is None else str(self._families[index])
        return {**super().info(index), "terrain": terrain}

    def observe(self, head: np.ndarray, tail: np.ndarray, rows: slice, moving: bool) -> None:
        super().observe(head, tail, rows, moving)
        nodes = self.params.n_nodes
        for k, w in enumerate(range(self.num)[rows]):
            m, slope = felt(self.positions[w], self._substrates[w])
            values = tail[k, self._felt]
            values[:nodes], values[nodes : 2 * nodes], values[2 * nodes :] = m, *slope.T

    def _advance(self) -> None:
        for w in range(self.num):
            one = slice(w, w + 1)
            advance(self.params, self.positions[one], self._moments[one], self.friction[one],
                    self._x_new[one], self.stats[one], self._grounds[w])  # fmt: skip

    def _weigh_centroids(self, rows: slice, moving: bool) -> None:
        """One worm at a time, each on its own ground (``_field`` of one worm)."""
        for w in range(self.num)[rows]:
            super()._weigh_centroids(slice(w, w + 1), moving)

    def _field(self, rows: slice) -> np.ndarray | None:
        """The field of the one worm ``rows`` selects, ``(1, n_nodes)``, or None."""
        field = self._substrates[rows.start].friction
        return None if field.is_uniform else field.evaluate(self.positions[rows])[0]
