"""What an agent of each task is measured by: its progress over an episode, and its names.

* ``forward`` (Worm-v0, WormWave-v1, Sheet-v0): the centroid's displacement along +x in
  body lengths; its rate is the speed.
* ``turn`` (WormTurn-v0): the rotation of the body's heading in radians (the unwrapped
  rear-to-front axis, ``crawl_env.tasks.frame``); its rate is the turning rate.
* ``goal`` (WormGoal-v0): the distance closed towards the goal in body lengths; its rate
  is a speed, and the episodes also count as reached or not (success rate, time to goal).

Each is the task's return without its bonus and cost terms, measured from the env's state
(not summed from rewards), so that a forward displacement is computed exactly as before.
"""

from __future__ import annotations

from dataclasses import dataclass

from crawl_env import body_of, task_of


@dataclass(frozen=True)
class Measure:
    """How a task's progress is measured from an unwrapped single env and named."""

    quantity: str  # "displacement": what the progress is
    unit: str  # "L": its unit
    rate: str  # "speed": what progress per unit time is called
    rate_unit: str  # "L/s"

    def start(self, unwrapped) -> float:
        """The state the progress is measured from, right after a reset."""
        return float(_VALUE[self.quantity](unwrapped))

    def progress(self, unwrapped, start: float) -> float:
        """The progress since ``start`` (``self.start`` at the reset), in ``self.unit``."""
        value = _VALUE[self.quantity](unwrapped)
        if self.quantity == "displacement":
            return float((value - start) / unwrapped.params.length)
        if self.quantity == "rotation":
            return float(value - start)
        return float(start - value)  # the distance to the goal, in body lengths, shrinks


_VALUE = {
    "displacement": lambda unwrapped: unwrapped.centroid[0],
    "rotation": lambda unwrapped: unwrapped.task.frame.angle[0],
    "distance closed": lambda unwrapped: unwrapped.task.distance[0],
}


def measure_of(env_id: str) -> Measure:
    """The measure of a crawl_env id's task (the sheet's time unit is ``mu L^2 / E``)."""
    task = task_of(env_id)
    if task == "turn":
        return Measure("rotation", "rad", "rate", "rad/s")
    if task == "goal":
        return Measure("distance closed", "L", "speed", "L/s")
    speed_unit = "L/s" if body_of(env_id) == "worm" else "L per unit time"
    return Measure("displacement", "L", "speed", speed_unit)
