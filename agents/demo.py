"""Open-loop demo: the paper's gait on Worm-v0, its speed, and a picture of the worm.

python -m crawl_agents.demo --out out/demo
"""

from __future__ import annotations

import math
from pathlib import Path

from PIL import Image

from crawl_agents.errors import CommandParser, number
from crawl_agents.gaits import rollout_wave
from crawl_agents.runfiles import wrote
from crawl_env.render.worm import draw_worm


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="python -m crawl_agents.demo", description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    parser.add_argument(
        "--seconds", type=number(float, above=0.0), default=10.0, help="duration of the gait"
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for friction in ("paper", "isotropic"):
        r = rollout_wave(1.0, 2 * math.pi, 2 * math.pi, args.seconds, {"friction": friction})
        print(
            f"paper gait, friction={friction:9s}: displacement {r['displacement']:+.3e} L, "
            f"speed {r['speed']:+.4f} L/s over {args.seconds:g} s"
        )
        if friction == "paper":
            path = args.out / "paper_gait.png"
            Image.fromarray(draw_worm(r["positions"], r["track"], 1.0).array()).save(path)
    wrote([path])


if __name__ == "__main__":
    main()
