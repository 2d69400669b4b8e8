"""The physics of crawl_env: numpy, scipy and numba only; never imports gymnasium.

Conventions, written down once
------------------------------
* Lengths are in body lengths ``L`` (default 1), time in the units of ``dt``; friction
  coefficients are per node (worm) or per unit reference area (sheet).
* Bodies are overdamped: every node obeys ``D_i v_i = G_i``, friction against internal
  force. Internal forces (elasticity, active moments, contraction) sum to zero force and
  zero torque in every configuration.
* Worm: nodes ``x_0 .. x_n``, **node 0 is the head**; reset straight with the head along
  ``+x`` and the centroid at the origin, ``x_i = (L/2 - s_i, 0)``, ``s_i = i L / n``.
  Bending moments act at interior nodes ``1 .. n-1`` as three forces normal to the chord
  ``x_{i+1} - x_{i-1}`` and enter the balance with the paper's sign,
  ``D_i v_i = -dPhi/dx_i - f^M_i``. A wave ``M_i = A sin(omega t - k s_i)`` with
  ``k > 0`` travels head to tail; with ``mu_n > mu_t`` the worm then moves head first
  (``+x``), against the wave.
* Forward is ``+x``. The reward of a step is the displacement of the body centroid along
  ``+x`` in body lengths.
* The theorem (Munoz, Condamin & Doste): under homogeneous isotropic friction the
  friction-weighted (contact) centroid never moves. The implicit solvers keep it fixed to
  round-off, not to solver tolerance.
* The sheet comes in linear (``sheet.linear``) and finite strain (``sheet.finite``). In finite
  strain the friction acts on the current area, so its weights move with the shape: each
  step keeps ``sum_i w_i(x_new) (x_new - x_old) = 0`` to round-off, and the contact
  centroid moves only as the areas change.
* Substrates (``substrate``): a friction field ``m(q)`` multiplying both coefficients where
  a material point is, and a surface given by its chart ``q -> X(q)``; flat, uniform ground
  is the default. On a surface the state stays the chart coordinates ``q`` of the nodes.
  The finite sheet on a curved surface is a membrane (``sheet.surface``): flat 3-D
  triangles through nodes held on the surface by its chart, stress-free as grown there; a
  friction field is taken where each node is at the start of a step (``sheet.fields``).
  With fixed (reference-area) weights the plane and the cylinder keep the weighted chart
  centroid to round-off; the sphere does not (the flatness condition).
"""
