"""The paper's headline claims, checked one by one against our numbers.

Claims (abstract and conclusion): against the optimised PD, the NMPC lowers ISE by 53-99.6 % and
ITAE by 82.5-98.5 %, with one NMPC tuning for both trajectories. A reduction claim **holds** on a
case when our reduction reaches the paper's lower bound, holds **only partly** when the NMPC is
better but by less, and **does not hold** when the PD is as good or better. A claim holds on a
plant when it holds on both trajectories there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

REDUCTION_CLAIMS = (
    ("ise", 53.0, 99.6),
    ("itae", 82.5, 98.5),
)


@dataclass(frozen=True, slots=True)
class CaseVerdict:
    """One metric, one trajectory, one plant, NMPC against one PD."""

    metric: str
    study: str
    plant: str
    pd_name: str
    nmpc: float
    pd: float
    reduction_pct: float
    claimed_min_pct: float
    verdict: str  # "holds" | "partly" | "does not hold" | "not measured"


def reduction_pct(nmpc: float, pd: float) -> float:
    """``100 (1 - nmpc / pd)``: how much lower the NMPC's value is, in percent of the PD's."""
    if not (math.isfinite(nmpc) and math.isfinite(pd)) or pd <= 0.0:
        return math.nan
    return 100.0 * (1.0 - nmpc / pd)


def _verdict(reduction: float, claimed_min: float, ok: bool) -> str:
    if not ok or math.isnan(reduction):
        return "not measured"
    if reduction >= claimed_min:
        return "holds"
    return "partly" if reduction > 0.0 else "does not hold"


def _metric(doc: Mapping[str, Any], name: str, metric: str) -> tuple[float, bool]:
    entry = doc["controllers"].get(name)
    if entry is None:
        return math.nan, False
    value = entry["metrics"].get(metric)
    return (math.nan if value is None else float(value)), entry["status"] == "ok"


def reduction_cases(
    docs: Mapping[tuple[str, str], Mapping[str, Any]], pd_names: Sequence[str] = ("pd", "pd_tuned")
) -> list[CaseVerdict]:
    """Every (metric, study, plant, PD variant) comparison with its verdict.

    Args:
        docs: Results documents keyed by (study, plant).
        pd_names: Which PD runs the NMPC is compared with.
    """
    cases = []
    for (study, plant), doc in docs.items():
        for metric, low, _high in REDUCTION_CLAIMS:
            nmpc, ok_n = _metric(doc, "nmpc", metric)
            for pd_name in pd_names:
                pd, ok_p = _metric(doc, pd_name, metric)
                if pd_name not in doc["controllers"]:
                    continue
                red = reduction_pct(nmpc, pd)
                cases.append(
                    CaseVerdict(
                        metric,
                        study,
                        plant,
                        pd_name,
                        nmpc,
                        pd,
                        red,
                        low,
                        _verdict(red, low, ok_n and ok_p),
                    )
                )
    return cases


def summarise(cases: Sequence[CaseVerdict], metric: str, pd_name: str) -> dict[str, str]:
    """Per plant: "holds", "partly", "does not hold" or "mixed" over the trajectories."""
    by_plant: dict[str, list[str]] = {}
    for case in cases:
        if case.metric == metric and case.pd_name == pd_name:
            by_plant.setdefault(case.plant, []).append(case.verdict)
    out = {}
    for plant, verdicts in by_plant.items():
        unique = set(verdicts)
        out[plant] = verdicts[0] if len(unique) == 1 else "mixed (" + ", ".join(verdicts) + ")"
    return out


def same_nmpc_config(configs: Sequence[Mapping[str, Any]]) -> bool:
    """Whether every study flew the NMPC with one and the same configuration."""
    return len(configs) > 0 and all(c == configs[0] for c in configs)
