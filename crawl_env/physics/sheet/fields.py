"""Friction fields under the sheets: the substrate's multiplier ``m(q)`` where each node is.

A friction field (``crawl_env.physics.substrate``) multiplies the friction of a material
point where it *is*, whichever band it belongs to; it composes with the bands' multipliers
(lifting) by product. The chart point of a node at ``x`` is ``q = x - (L/2, L/2)``
(``SheetParams.centre``). Where the field is evaluated, and what that keeps exact:

- **At the nodes.** The lumped friction weights are the vertex rule applied to the
  dissipation ``integral mu m |v|^2 dA / 2`` of each triangle: ``w_i = m(q_i) sum_{e ∋ i}
  mu m_e A_e / 3``, the same rule that lumps the uniform weights. A uniform field gives the
  sheets' own weights, and the friction force on a node stays ``-w_i v_i``, parallel to
  its velocity (isotropic), so no spurious torque or drift appears.
- **At the start of each step** (``q_old``). Each step is backward Euler with the friction
  coefficients frozen at its start, ``W(q_old) (q_new - q_old) / dt = F(q_new)``: the
  linear sheet's step stays one linear solve, the finite sheets' Newton matrix needs no
  gradient of ``m``, and since the internal forces sum to zero the step's balance
  ``sum_i w_i(q_old) (q_new - q_old)_i = 0`` holds to round-off (each step ends on it by
  a translation, which changes neither ``F`` nor ``W(q_old)``): the discrete ``sum_i
  m(x_i) w_i v_i = 0``, with ``m`` where the nodes were when the step began, as the worm's
  lifted friction acts where the nodes are when it changes. The lag is of first order in
  ``dt``, the order of backward Euler itself (tested by refining ``dt``).

Mirror images are exact: a mirrored field under a mirrored sheet (a mirror-symmetric mesh,
``diagonals="quadrants"``) with mirrored contractions steps as the mirror image.
"""

from __future__ import annotations

import numba
import numpy as np

from crawl_env.physics.kernels import copy_into
from crawl_env.physics.sheet.banded import (
    AXES,
    back_substitute,
    factor_shifted,
    translate_to_balance,
)
from crawl_env.physics.substrate import friction_many


@numba.njit(cache=True)
def node_multipliers(field, rest, centre, u, out):
    """``out[i] = m(q_i)`` ``(n_nodes,)``, ``q_i = rest_i + u_i - centre`` (``rest: (n_nodes,
    2)``, ``u: (2 n_nodes,)``); ``field = (kind, params, table)`` as ``friction_at`` takes, and
    its values (``friction_many``: one loop over the nodes, a texture's modes summed at once)."""
    kind, params, table = field
    n_nodes = out.shape[0]
    q = np.empty((n_nodes, 2))
    for i in range(n_nodes):
        q[i, 0] = rest[i, 0] + u[2 * i] - centre[0]
        q[i, 1] = rest[i, 1] + u[2 * i + 1] - centre[1]
    value = np.empty((n_nodes, 3))
    friction_many(kind, params, table, q, value, np.empty((10, n_nodes)))
    for i in range(n_nodes):
        out[i] = value[i, 0]


@numba.njit(cache=True)
def field_step(system, field, rest, centre, mu_over_dt, u_old, contraction, friction, u_new):
    """The linear sheet's step over a friction field, ``(W(q_old)/dt + K) u_new = W(q_old)
    u_old / dt + sum_j eps_j F_j`` for every sheet, in the identity basis.

    ``system = (stiffness_band, band_forces, band_areas)``: ``K`` in padded band storage
    (``sheet.banded``), the band forces ``F_j`` ``(n_bands, n_dofs)`` and lumped areas
    ``(n_bands, n_nodes)``; ``u_old``, ``u_new``: ``(batch, n_dofs)``; ``contraction``,
    ``friction``: ``(batch, n_bands)`` (floored multipliers). The weights change with the
    positions, so every step factors its matrix anew.
    """
    stiffness_band, band_forces, band_areas = system
    n_bands, n_nodes = band_areas.shape
    n = 2 * n_nodes
    weights = np.empty(n_nodes)
    shift = np.empty(n)
    factor = np.empty_like(stiffness_band)
    work = np.empty(stiffness_band.shape[0])
    for s in range(u_old.shape[0]):
        node_multipliers(field, rest, centre, u_old[s], weights)
        work[:] = 0.0
        for i in range(n_nodes):
            area = 0.0
            for b in range(n_bands):
                area += friction[s, b] * band_areas[b, i]
            weights[i] *= area
            shift[2 * i] = shift[2 * i + 1] = mu_over_dt * weights[i]
        for i in range(n):
            force = 0.0
            for b in range(n_bands):
                force += contraction[s, b] * band_forces[b, i]
            work[i] = shift[i] * u_old[s, i] + force
        factor_shifted(stiffness_band, shift, factor, work)
        back_substitute(factor, work)
        copy_into(work[:n], u_new[s])
        translate_to_balance(weights, AXES, u_old[s], u_new[s])
