"""Cross-checking hand-derived Jacobians against Ψ's, in every convention users write them."""

from ._check import JacobianCheckReport as JacobianCheckReport
from ._check import check_jacobian as check_jacobian
from ._reference import JACOBIAN_CONVENTIONS as JACOBIAN_CONVENTIONS
from ._reference import jacobian_rate as jacobian_rate
from ._reference import reference_jacobian as reference_jacobian
