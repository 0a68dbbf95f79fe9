"""Anchor layouts and their gradient-based optimisation away from singularity (optax)."""

from ._bounds import default_objective as default_objective
from ._design import DesignResult as DesignResult
from ._design import Optimiser as Optimiser
from ._design import optimise_design as optimise_design
from ._layouts import LAYOUTS as LAYOUTS
from ._layouts import CubicLayout as CubicLayout
from ._layouts import FreeLayout as FreeLayout
from ._layouts import SemiRegularLayout as SemiRegularLayout
from ._layouts import SymmetricLayout as SymmetricLayout
from ._layouts import initial_layout as initial_layout
from ._layouts import layout_platform as layout_platform
from ._layouts import semi_regular_platform as semi_regular_platform
from ._objective import DesignObjective as DesignObjective
from ._objective import DesignProblem as DesignProblem
from ._objective import design_problem as design_problem
from ._objective import smooth_max as smooth_max
from ._report import check_designs as check_designs
from ._report import design_summary as design_summary
from ._report import format_design_comparison as format_design_comparison
from ._study import DesignStudy as DesignStudy
from ._study import design_study as design_study
from ._terms import DesignTerms as DesignTerms
from ._terms import design_objective as design_objective
from ._terms import design_terms as design_terms
from ._terms import evaluate_design as evaluate_design
