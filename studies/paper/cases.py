"""The runs of the paper's Section 5 campaign (Figs. 6-12): each the paper's closed loop with some controller
parameters changed (qauv.studies.paper.study runs them, qauv.studies.paper.validation judges them)."""
import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Case:
    """One run: its name (folder), legend label and the controller parameters it changes."""

    name: str
    label: str
    controller: dict[str, object] = field(default_factory=dict)


TYPES = [Case(f"type{k}", f"Type{k}", {"controller_type": k}) for k in (1, 2, 3)]
BASE = TYPES[2]  # Type 3, spiral at 0.01 pi rad/s, delta = 0.1, signum and anti-windup on
RATES = [Case(f"rate_{k:03d}pi", f"{k / 1000:g}π rad/s", {"ref_omega": k / 1000 * math.pi}) for k in (4, 6, 8)]
DELTA = [Case("delta_neg_signum", "δ = -0.1, with sgn(δ)", {"delta": -0.1}),
         Case("delta_neg_no_signum", "δ = -0.1, without sgn(δ)", {"delta": -0.1, "use_signum": False})]
NO_ANTIWINDUP = Case("no_antiwindup", "without anti-windup", {"use_antiwindup": False})
CASES = TYPES + RATES + DELTA + [NO_ANTIWINDUP]
