"""Strategies evaluated exactly: worst-case values of a fixed controller or attacker and the
L = U optimality certificate (:mod:`.evaluate`), the same in rational arithmetic on small
products (:mod:`.exact`), and randomised controllers (:mod:`.randomised`)."""

from secplan.verify.evaluation.evaluate import (
    CERTIFICATE_TOL,
    Certificate,
    Evaluation,
    certify,
    evaluate_attacker,
    evaluate_controller,
)
from secplan.verify.evaluation.exact import ExactCertificate, certify_exact
from secplan.verify.evaluation.randomised import (
    evaluate_randomised_controller,
    mix_controller,
    pure_strategy,
    validate_distribution,
)

__all__ = [
    "CERTIFICATE_TOL", "Certificate", "Evaluation", "certify", "evaluate_attacker", "evaluate_controller",
    "ExactCertificate", "certify_exact",
    "evaluate_randomised_controller", "mix_controller", "pure_strategy", "validate_distribution",
]
