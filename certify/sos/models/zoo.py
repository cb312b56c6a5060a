"""Certificates for the polynomial models of the zoo (``symhop certify --model NAME``).

For a model spec whose closed loop, guards, resets and mode energies are polynomial
(``spec.polynomial``), with ``E_m`` the energy of mode ``m`` (:attr:`Mode.energy`):

* ``positivity``: ``E_m >= 0`` on the domain of ``m``;
* ``decrease``: ``dE_m/dt = grad E_m . F_m <= 0`` on the domain (energy never grows
  along the flow);
* ``jump``: ``E_target(R(x)) <= E_source(x)`` on each guard set (never grows at an
  event).

Each is certified (an exact SOS proof), refuted (an exact counterexample) or undecided,
by :func:`certify.sos.decide.run.decide_conditions`.  The certificate's origin names the
model by its loader reference, options and every parameter value, so
:mod:`certify.sos.files.binding` rebuilds exactly what it is about.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Mapping

import casadi as ca

from symhop.models.spec import ModelSpec

from ..cache.store import ClaimCache
from ..claims.conditions import Condition
from ..decide.run import Run, decide_conditions
from ..hybrid.system import PolySystem, from_hybrid, poly_of_casadi
from ..poly.polynomial import Poly

#: The function name of the mode energies in a zoo certificate.
ENERGY = "E"


def model_polysystem(spec: ModelSpec) -> tuple[PolySystem, dict[str, dict[str, Poly]]]:
    """Exact closed-loop data of ``spec`` and its mode energies (``{"E": {mode: poly}}``)."""
    if not spec.polynomial:
        raise ValueError(f"model {spec.name!r} is not polynomial (its spec says so): "
                         "symhop certify reads polynomial closed loops only")
    missing = [m.name for m in spec.system.modes if m.energy is None]
    if missing:
        raise ValueError(f"model {spec.name!r} has no energy in modes {missing}: the zoo "
                         "certificate is about the mode energies")
    system = spec.system
    ps = from_hybrid(system)
    x = ca.SX.sym("x", system.nx)
    p = ca.SX.sym("p", system.npar)
    values = [float(v) for v in system.params]
    energies = {m.name: poly_of_casadi(m.energy(x, p), x, p, values)  # type: ignore[misc]
                for m in system.modes}
    return ps, {ENERGY: energies}


def model_conditions(ps: PolySystem) -> list[Condition]:
    """The claims of the module docstring, for every mode and guard."""
    conds: list[Condition] = []
    for m in ps.modes:
        conds.append(Condition("positivity", ENERGY, m.name, on_domain=True))
        conds.append(Condition("decrease", ENERGY, m.name))
    for g in ps.guards:
        conds.append(Condition("jump", ENERGY, g.source, guard=g.name))
    return conds


def code_record() -> dict[str, str]:
    """The installed version and the certifier's source digest (as the hopper's origin)."""
    from ..files.certificate import source_digest

    try:
        from importlib.metadata import version
        code_version = version("symhop")
    except Exception:  # noqa: BLE001 - not installed as a distribution: say so
        code_version = "unknown"
    return {"version": code_version, "source": source_digest()}


def origin(spec: ModelSpec, cone: str) -> dict[str, object]:
    """What a certificate of ``spec`` is about, enough to rebuild it (:func:`regenerate`)."""
    source = spec.source
    return {
        "model": spec.name, "target": source.target if source else spec.name,
        "options": {k: v for k, v in (source.options if source else ())},
        "params": {n: repr(float(v)) for n, v in zip(spec.system.param_names,
                                                       spec.system.params)},
        "cone": cone, "code": code_record(),
    }


def outside_registry(org: Mapping[str, Any]) -> bool:
    """Whether the model ``org`` names is code outside the model registry (a module or a
    file), which verification imports only with ``--trust-model``."""
    from symhop.models.registry import REGISTRY

    return "target" in org and org["target"] not in set(REGISTRY) | set(REGISTRY.values())


def regenerate(org: Mapping[str, Any], trust_model: bool = False
               ) -> tuple[PolySystem, dict[str, dict[str, Poly]], list[Condition]]:
    """The system, energies and claims of the model ``org`` names, re-extracted.

    Only models of the registry are rebuilt unless ``trust_model``: a certificate's
    ``target`` naming a module or a file would otherwise make verification import and
    run code that the file chose (``symhop verify --trust-model`` opts in)."""
    from symhop.models import load_model
    from symhop.models.registry import REGISTRY

    if outside_registry(org) and not trust_model:
        raise ValueError(f"its target {org['target']!r} is code outside the model registry "
                         f"({', '.join(sorted(REGISTRY))}); verification does not import code "
                         "a file names unless asked: `symhop verify --trust-model` if you "
                         "trust that file")

    spec = load_model(org["target"], dict(org["options"]),
                      {k: float(v) for k, v in org["params"].items()})
    if spec.name != org["model"]:
        raise ValueError(f"target {org['target']!r} builds model {spec.name!r}, not "
                         f"{org['model']!r}")
    ps, funcs = model_polysystem(spec)
    return ps, funcs, model_conditions(ps)


@dataclass
class ModelCertification:
    """The run of :func:`certify_model` and what it took."""

    run: Run
    model: str
    cone: str
    seconds: float

    def summary(self) -> dict[str, object]:
        """A JSON-ready summary (``symhop certify --model ... --json``)."""
        return {"model": self.model, "cone": self.cone, "counts": self.run.counts(),
                "seconds": round(self.seconds, 3),
                "results": [r.summary() for r in self.run.results]}


def certify_model(spec: ModelSpec, cone: str = "sos", jobs: int = 1,
                  cache: ClaimCache | None = None, scheduler: Any = None) -> ModelCertification:
    """Certify the energy claims of ``spec`` (module docstring); ``jobs``, ``cache`` and
    ``scheduler`` as :func:`certify.sos.decide.run.decide_conditions`."""
    t0 = time.perf_counter()
    ps, funcs = model_polysystem(spec)
    conds = model_conditions(ps)
    run = decide_conditions(ps, conds, funcs, cone=cone, jobs=jobs, cache=cache,
                            scheduler=scheduler)
    run = Run(ps, run.results, run.functions, origin(spec, cone))
    return ModelCertification(run, spec.name, cone, time.perf_counter() - t0)
