"""The contractile sheet (the paper's Example 1): a square of P1 triangles in plane stress
on a substrate with viscous friction, contracted and lifted band by band.

=================  ==========================================================
``params``         ``SheetParams``, the parameters every sheet shares
``mesh``           the structured mesh, its bands, strain operators and the
                   plane-stress elasticity
``system``         the banded step system, in the mirror basis where it splits
``linear``         the small-strain sheet: one linear backward-Euler solve per
                   step
``fields``         friction fields under both sheets (the linear sheet's step
                   over one)
``banded``         the banded Cholesky and LU factorisations the sheets use
``finite``         the finite-strain (neo-Hookean) sheet on flat, uniform
                   ground, friction on the current area; ``build_sheet``
``surface``        the finite sheet on any substrate: a membrane on a curved
                   surface, friction fields, reference-area friction
``finite_solver``  the chord-then-Newton implicit step of both finite sheets
``hyper``          the flat sheet's residual, tangent and area-weight kernels
``membrane``       the membrane's residual, tangent and weight kernels
=================  ==========================================================
"""

from crawl_env.physics.sheet.finite import FiniteSheet, build_sheet
from crawl_env.physics.sheet.linear import Sheet, SheetParams
from crawl_env.physics.sheet.surface import SurfaceSheet

__all__ = ["FiniteSheet", "Sheet", "SheetParams", "SurfaceSheet", "build_sheet"]
