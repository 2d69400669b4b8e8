"""Sheet-v0: the paper's contractile finite-element sheet, driven band by band."""

from __future__ import annotations

import numpy as np

from crawl_env.bodies.sheet import SheetBody
from crawl_env.envs.single import SingleBodyEnv
from crawl_env.render.sheet import draw_sheet
from crawl_env.tasks.base import TaskCore
from crawl_env.tasks.forward import Forward


class SheetForward(TaskCore):
    """The sheet crawling along +x: the batch core of ``Sheet-v0``."""

    body_class = SheetBody
    task_class = Forward


class SheetEnv(SingleBodyEnv):
    """
    ## Description
    A square elastic sheet ``[0, L]^2`` lies on a viscous substrate over its whole area
    (Munoz, Condamin & Doste, *On the net displacement of contact surface centroid in
    contractile bodies*, Example 1). It is cut into ``n_bands`` vertical bands of equal
    width; each band can contract isotropically (an eigenstrain) and, with
    ``friction_control``, lift off the substrate by lowering its friction. The dynamics
    are overdamped, plane-stress linear elasticity on a P1 mesh, one backward-Euler solve
    per step (``crawl_env.physics.sheet.linear``). The slowest elastic relaxation of the default
    sheet takes about ``0.17 mu L^2 / E``; the default step is ``0.05 mu L^2 / E``, so the
    sheet settles within a few steps of a change of action.

    Under friction that does not change, no contraction moves the contact (friction-
    weighted) centroid, and with homogeneous friction the body centroid neither: the return
    is zero to round-off. Crawling needs friction that changes in time, e.g. an inchworm
    (lift the rear and contract, lift the front and relax). The task is to move along +x.

    With ``kinematics="finite"`` the sheet is a compressible neo-Hookean solid in finite
    strain, contracting by a multiplicative eigenstrain (``F = F_e F_c``), and the
    substrate's friction acts on the *current* contact area
    (``crawl_env.physics.sheet.finite``). Each step still balances friction exactly,
    ``sum_i w_i(x_new) (x_new - x_old) = 0``, but the weights ``w_i`` follow the area, so
    bands whose areas change out of phase move the sheet even under homogeneous, constant
    friction: by about ``eps^2`` per cycle, where the linear sheet returns zero.

    With ``substrate`` the sheet lies on other ground than flat and uniform
    (``crawl_env.physics.substrate``): a friction field ``m(q)`` multiplies the friction
    where each node *is* (both kinematics), and with ``kinematics="finite"`` a surface (a
    cylinder, a sphere, a washboard ...) carries the sheet as a membrane grown stress-free
    on it (``crawl_env.physics.sheet.surface``). With ``friction_area="reference"`` friction
    acts per unit reference area (fixed weights, no area-change mechanism): then under
    homogeneous fixed friction nothing moves the sheet on the plane, nor on a cylinder (its
    axial centroid and its mean angle about the axis stay put, to round-off), while on a
    sphere a non-reciprocal contraction cycle moves it, by about the Gaussian curvature
    times the area the cycle encloses (the site's page *The contractile sheet on a curved
    substrate*).

    ## Action Space
    ``Box(-1, 1, (n_bands,) or (2 n_bands,), float32)``. Finite values outside ``[-1, 1]``
    are clipped; NaN, inf, a wrong shape or anything but real numbers raise ``ValueError``.

    | Index               | Meaning                   | Physical value                       |
    |---------------------|---------------------------|--------------------------------------|
    | ``j < n_bands``     | contraction of band ``j`` | ``eps_j = max_contraction (a+1)/2``  |
    | ``n_bands + j``     | friction of band ``j``    | ``m_j = min_friction``               |
    | (friction_control)  | (times ``mu``)            | ``+ (1 - min_friction) (a+1)/2``     |

    Without ``friction_control`` every band keeps ``m_j = 1``. A multiplier below ``1e-3``
    is raised to ``1e-3`` by the solver, so even a fully lifted sheet stays well posed.

    ## Observation Space
    ``Box(low, high, (4 n_bands + 4,), float32)``, egocentric (no absolute position);
    "unbounded" entries use the largest float32 as bound (finite, so no checker warning):

    | Index                  | Observation                                    | Range         |
    |------------------------|------------------------------------------------|---------------|
    | ``j``                  | band ``j`` mean strain ``eps_xx`` (from ``u``) | unbounded     |
    | ``n_bands + j``        | band ``j`` mean strain ``eps_yy``              | unbounded     |
    | (finite kinematics)    | (band means of ``F_xx - 1``, ``F_yy - 1``)     |               |
    | ``2 n_bands + j``      | band ``j`` contraction ``eps_j`` of last step  | [0, max_con.] |
    | ``3 n_bands + j``      | band ``j`` friction multiplier ``m_j``         | [0, 1]        |
    | ``4 n_bands + (0, 1)`` | body-centroid velocity (x, y), ``L`` per time  | unbounded     |
    | ``4 n_bands + (2, 3)`` | (contact - body centroid) / ``L``, (x, y)      | [-2, 2]       |

    On a surface the strains are band means of the gradient of the chart displacement
    (over the flat reference square), and the centroids are places on the ground (Rewards).

    ## Rewards
    ``reward = reward_forward + reward_ctrl``: ``reward_forward`` is the displacement of the
    body (area-weighted) centroid along +x during the step, in body lengths, so the return
    is the net displacement; ``reward_ctrl = -ctrl_cost_weight * |a|^2`` is zero by default.

    On a substrate both centroids are places on the ground, in the sheet's frame
    (``Sheet.ground_centroid``): weighted means of the chart positions on the plane, under a
    height field (its planar coordinates) and on a cylinder (arc lengths along and around
    the axis, the quantities fixed weights keep); on a sphere of radius ``R``, ``L/2 + R
    alpha``, ``alpha`` the angle from the top to the weighted 3-D mean, about the sphere's
    centre, towards +x (and towards +y for the second entry). The reward on a sphere is
    thus the arc the sheet's centre of mass turns through about the sphere's centre.

    ## Starting State
    The undeformed sheet with its corner at the origin, all bands relaxed and in contact,
    plus independent uniform noise in ``[-reset_noise_scale, reset_noise_scale] L`` on every
    nodal displacement. On a curved surface the sheet is laid on it by the exponential map
    at its centre (each node at its rest distance from the centre, in its direction; the
    substrate's origin lies under the centre ``(L/2, L/2)``), stress-free, and the noise is
    on the chart displacement.

    ## Episode End
    ``terminated`` is always ``False``; the registered id truncates after 200 steps. With
    ``kinematics="finite"`` a step the solver cannot take (not seen at the defaults) also
    truncates: the sheet keeps its state and ``info["solver_failed"]`` is True.

    ## Info
    ``centroid`` and ``contact_centroid`` ``(2,)`` arrays (absolute positions after the
    step), ``x_position``, ``x_velocity`` (body centroid, body lengths per unit time),
    ``reward_forward``, ``reward_ctrl`` and ``solver_failed``. The centroid is weighted by
    lumped reference area (the centre of mass); the contact centroid by friction, over the
    current area with finite kinematics (unless ``friction_area="reference"``), times the
    substrate's friction field where the nodes are: the weights the next step uses. Over a
    cycle that returns the sheet to its shape both move by the same amount.

    ## Arguments
    Each is checked at construction against its range (``crawl_env.bodies.keywords``): a
    value outside is a ``ValueError`` naming it, an unknown keyword a ``TypeError`` that
    suggests the closest. Choose units in which the dimensional arguments lie in
    ``[1e-6, 1e6]``.

    | Argument             | Default | Range          | Meaning                                  |
    |----------------------|---------|----------------|------------------------------------------|
    | ``nx``, ``ny``       | 12, 12  | 1 .. 64        | mesh cells along x and y                 |
    | ``n_bands``          | 6       | 1 .. ``nx``    | vertical bands                           |
    | ``length``           | 1.0     | [1e-6, 1e6]    | side ``L`` of the sheet                  |
    | ``youngs_modulus``   | 1.0     | [1e-6, 1e6]    | ``E``                                    |
    | ``poisson_ratio``    | 0.3     | [-0.99, 0.5)   | ``nu``                                   |
    | ``mu``               | 1.0     | [1e-6, 1e6]    | friction per unit area of a band         |
    | ``max_contraction``  | 0.1     | [0, 1); finite:| eigenstrain of a fully contracted band   |
    |                      |         | [0, 0.5]       |                                          |
    | ``friction_control`` | True    | True, False    | actions also set band friction           |
    | ``min_friction``     | 0.0     | [0, 1]         | multiplier of a lifted band (floor 1e-3) |
    | ``dt``               | 0.05    | [1e-6, 1e6],   | step, ``0.05 mu L^2 / E`` at the         |
    |                      |         | <= 1e4 mu L^2/E| defaults (a longer one is singular)      |
    | ``reset_noise_scale``| None    | [0, 0.1 / nx]  | nodal noise at reset, body lengths;      |
    |                      |         | (max(nx, ny))  | None: ``min(1e-3, 0.1 / max(nx, ny))``   |
    | ``ctrl_cost_weight`` | 0.0     | [0, 1e6]       | weight of the squared-action cost        |
    | ``n_substeps``       | 1       | 1 .. 64        | backward-Euler steps per ``dt``          |
    | ``kinematics``       | linear  | linear, finite | small strain, or finite strain (neo-     |
    |                      |         |                | Hookean, friction over the current area) |
    | ``contraction``      | isotropic| isotropic,    | ``F_c = (1 - eps) I``; ``isochoric``     |
    |                      |         | isochoric      | (finite only): ``diag(1-eps, 1/(1-eps))``|
    | ``newton_tol``       | 1e-8    | [1e-15, 1e-3]  | finite only: the step's last Newton      |
    |                      |         |                | update is below ``newton_tol L``         |
    | ``substrate``        | None    | None, a preset,| the ground: flat and uniform (None,      |
    |                      |         | a dict, a      | "flat"), a friction field or a surface   |
    |                      |         | ``Substrate``  | (below)                                  |
    | ``friction_area``    | current | current,       | finite: friction per unit current or     |
    |                      |         | reference      | reference (fixed weights) area; linear:  |
    |                      |         |                | the same                                 |
    | ``render_mode``      | None    | "rgb_array"    | ``render()`` returns an RGB array        |

    ``substrate`` is read by ``crawl_env.physics.substrate.as_substrate``: a preset name of a
    friction field (``"stripes"``, ``"gradient"``, ``"patches"``, ``"texture"``, ``"grid"``)
    or of a surface (``"cylinder"``, ``"sphere"``, ``"washboard"``, ``"ratchet"``,
    ``"terrain"``) with its defaults, a dict ``{"friction": ..., "surface": ...}`` whose
    values are names or dicts ``{"kind": name, **parameters}``, or a ``Substrate``. Each preset
    checks its own parameters (``stripes`` ``period`` in ``[1e-6, 1e6]``, a ``sphere``
    ``radius`` in ``[1e-3, 1e6]`` ...). Refused, each with a one-line ``ValueError`` that
    begins with ``substrate``: a curved surface (anything but flat) under the linear sheet
    (a plane-stress body on flat ground: use ``kinematics="finite"``), and a cylinder or
    sphere of radius below ``sqrt(2) L / pi`` (the sheet must lie within a quarter turn).

    Stepping before ``reset()`` raises ``gymnasium.error.ResetNeeded``.

    ## Version History
    - v0, unchanged at the defaults: ``reset_noise_scale`` defaults to
      ``min(1e-3, 0.1 / max(nx, ny))`` and is bounded by a tenth of a cell; ``dt`` is bounded
      by ``1e4`` viscous times.
    - v0: initial release.
    - v0, later: the keywords ``kinematics``, ``contraction`` and ``newton_tol`` (finite
      strain, opt-in). The id keeps its version because its default dynamics,
      observations and rewards are unchanged bit for bit (tested against trajectories
      recorded before the change); a version bump marks a change of what the default id
      does, not a new option.
    - v0, later: the keywords ``substrate`` and ``friction_area`` (opt-in). Flat, uniform
      ground with current-area friction, the defaults, steps bit for bit as before, however
      it is spelt (tested).
    """

    core_class = SheetForward

    @property
    def sheet(self):
        """The physics object (mesh, stiffness, solver) shared by the batch."""
        return self.body.sheet

    @property
    def friction_control(self) -> bool:
        return self.body.friction_control

    @property
    def reset_noise_scale(self) -> float:
        return self.body.reset_noise_scale

    @property
    def ctrl_cost_weight(self) -> float:
        return self.task.ctrl_cost_weight

    @property
    def positions(self) -> np.ndarray:
        """A copy of the deformed nodal positions ``(n_nodes, 2)``."""
        return self.sheet.positions(self.body.u[0])

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        mesh, batch = self.sheet.mesh, self.body
        return draw_sheet(
            self.positions,
            mesh.triangles,
            mesh.element_band,
            batch.contraction[0],
            batch.friction[0],
            self.params.max_contraction,
            self.params.length,
            caption=self._caption(""),
            substrate=self.params.substrate,
            origin=self.params.centre,
            surface_positions=self.sheet.surface_positions(self.body.u[0]),
        ).array()
