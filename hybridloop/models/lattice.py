"""The crossbridge lattice's physical parameters (`LatticeParams`), one record for both models.

The Monte Carlo (``models.crossbridge.CrossbridgeParams``) and its mean-field limit
(``models.meanfield.rhs.MeanfieldParams``) both extend it with their own discretisation.

The lattice is Walcott's (2014, the paper's Methods): N motors on periodic rings; a detached
motor attaches at rate β(i, j, ε) set by the distances i, j to the nearest attached motor on
its left and right (the Methods' five cases over the coupling range C), with strain
x ~ N(0, 1/D); an attached motor detaches at g(x) = exp(−E(x + 1))/K. Units are the model's
own: time 1/k_a, length one power stroke d, force k·d per motor. Each field's unit and
meaning are in its metadata (``LATTICE_FIELDS``), for whoever documents or checks them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields


def _param(default, unit: str, doc: str):
    return field(default=default, metadata={"unit": unit, "doc": doc})


@dataclass(frozen=True)
class LatticeParams:
    """The lattice's physics (defaults: the paper's Methods)."""

    n: int = _param(500_000, "", "number of crossbridges N (lattice sites); 0 stands for the "
                    "mean-field limit N → ∞")
    C: int = _param(11, "sites", "coupling range: β(i, j, ε) of the Methods' five cases")
    D: float = _param(100.0, "1/d²", "stiffness parameter: attachment strains are drawn from "
                      "N(0, 1/D)")
    E: float = _param(1.0, "1/d", "strain dependence of detachment g(x) = exp(-E (x+1)) / K")
    K: float = _param(0.2, "k_a/k_d", "detachment scale of g(x) = exp(-E (x+1)) / K")
    distance: str = _param("lattice", "", "how i and j count: \"lattice\" = lattice distance "
                           "(adjacent neighbour at 1), \"gaps\" = empty sites in between "
                           "(adjacent at 0)")
    groups: int = _param(1, "", "independent sub-ensembles of n/groups motors, also reported "
                         "one by one: replicas within one run (1 for the deterministic mean "
                         "field)")
    equilibrate: float = _param(60.0, "1/k_a", "duration of the isometric pre-run at L(0) and "
                                "ε(0)")


# name → (unit, meaning) of every lattice parameter
LATTICE_FIELDS: dict[str, tuple[str, str]] = {
    f.name: (f.metadata["unit"], f.metadata["doc"]) for f in fields(LatticeParams)}
