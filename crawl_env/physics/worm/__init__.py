"""The paper's overdamped worm (its Example 2): a chain of ``n_segments`` springs with
bending moments at its interior nodes, on a substrate with viscous friction.

==================  ============================================================
``step``            parameters (``WormParams``), the reset shape, the graded SDIRK2
                    implicit step and its batched numba kernels
``forces``          elastic and moment forces, friction, the analytic Newton matrix
``banded``          banded LU of the Newton matrix (and its transposed solve)
``adjoint``         exact gradients of the displacement through the solver's steps
``wave``            the travelling wave of moments ``M_i = A sin(omega t - k s_i)``
``ground``          the substrate's path (flat, a friction field, a surface), the stage
                    residual and Newton matrix on each
``surface``         the worm on a surface: 3-D forces, friction in the tangent plane
``surface_matrix``  the exact Newton matrix of a stage on a surface
==================  ============================================================
"""

# the function step stays in its module: re-exported here, its name would hide the module
# crawl_env.physics.worm.step behind the function
from crawl_env.physics.worm.step import WormParams, advance, straight_positions

__all__ = ["WormParams", "advance", "straight_positions"]
