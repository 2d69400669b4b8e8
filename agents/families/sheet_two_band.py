"""``sheet-two-band``: the sheet's two-band contraction cycle without lifting
(``crawl_agents.gaits.two_band_action``: its rear and front halves contracting out of phase),
its period, phase and amplitude searched, all cycles in one native vector env. It applies
to a sheet that cannot lift (``friction_control=False``), on any ground its env kwargs give
(``--env-kwargs``). On the plane only the finite-strain sheet moves under it (its friction
acts on the current area, which the cycle changes); with fixed weights
(``friction_area="reference"``) only a curved substrate moves it, a sphere but not a
cylinder (``configs/sheet_sphere_ppo.yaml``)."""

from __future__ import annotations

import numpy as np

from crawl_agents.families.base import GridFamily
from crawl_agents.gaits import rollout_two_band
from crawl_env import entry_of
from crawl_env.bodies.sheet import SheetBody
from crawl_env.tasks.forward import Forward

PERIODS = (2, 3, 4, 5, 6, 8, 10, 12, 14, 16, 20, 24, 32, 40)  # control steps
PHASES = tuple(np.pi * k / 8 for k in range(-7, 9))  # the front band's lag
AMPLITUDES = (0.25, 0.5, 0.75, 1.0)  # fraction of max_contraction


class SheetTwoBand(GridFamily):
    kind = "sheet-two-band"
    help = (
        "the sheet's two-band contraction cycle (rear and front halves, no lifting) with its "
        "period, phase and amplitude searched"
    )
    body, task = SheetBody, Forward
    parameters = ("period_steps", "phase", "amplitude")
    seconds = 10.0
    command_kwargs = {"kinematics": "finite", "friction_control": False}

    def applies(self, config) -> bool:
        return not config.friction_control

    def grid(self, env_id: str, env_kwargs: dict, seconds: float) -> list[dict]:
        """Every cycle of ``PERIODS`` x ``PHASES`` x ``AMPLITUDES``."""
        dt = entry_of(env_id).configure(env_kwargs).params.dt
        n_steps = int(round(seconds / dt))
        grid = [(p, f, a) for p in PERIODS for f in PHASES for a in AMPLITUDES]
        periods, phases, amplitudes = (np.array(column) for column in zip(*grid, strict=True))
        displacement = rollout_two_band(n_steps, periods, phases, amplitudes, env_kwargs,
                                        num_envs=len(grid), env_id=env_id)  # fmt: skip
        return [
            {
                "period_steps": int(p),
                "phase": float(f),
                "amplitude": float(a),
                "displacement": float(d),
                "speed": float(d / (n_steps * dt)),
            }
            for p, f, a, d in zip(periods, phases, amplitudes, displacement, strict=True)
        ]

    def speed(self, env_id, gait, seconds, env_kwargs, seeds=(0,)) -> float:
        dt = entry_of(env_id).configure(env_kwargs).params.dt
        n_steps = int(round(seconds / dt))
        args = (gait["period_steps"], gait["phase"], gait["amplitude"])
        return float(rollout_two_band(n_steps, *args, env_kwargs, env_id=env_id)[0]
                     / (n_steps * dt))  # fmt: skip

    def describe(self, gait: dict) -> str:
        return (
            f"two-band cycle: period {gait['period_steps']} steps, front lagging by "
            f"{gait['phase'] / np.pi:+.3f} pi, amplitude {gait['amplitude']:g} max_contraction"
        )
