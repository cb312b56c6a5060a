"""Re-check a certificate in exact rational arithmetic, bound to the model it names.

No solver and no floating point.  Four layers, each reporting one message per problem:

1. **Schema** (:mod:`.schema`): the file is strict JSON of the declared layout (no key
   twice, booleans are booleans, exponents non-negative integers, names unique).
2. **Binding** (default): the certificate's ``origin`` names a model (controller, psi,
   kinematics, exact parameters, modes, cone, level); the system, the Lyapunov
   functions and the list of claims are re-extracted from that model and must equal the
   file's: no claim deleted or added, no margin, polynomial, id or claim text changed.
   ``standalone=True`` skips this and checks internal consistency only: it then proves
   statements about *the system written in the file*, whatever model that is.
3. **References**: every condition names an existing mode, guard, function and
   constraint, and a bound's polynomial equals the constraint of that name.
4. **Proofs**, per claim (:mod:`.proofs`):

   * ``certified``: every Gram matrix is symmetric and in the cone (exact LDL^T for SOS,
     exact diagonal dominance for DSOS, after the stored positive scaling for SDSOS);
     ``base - sum_k m_k t_k == z^T Q z`` holds coefficient by coefficient; and the claim
     is not vacuous (:mod:`.vacuity`: a non-constant function, a witness point of its set);
   * ``refuted``: the stored rational point satisfies the defining inequalities exactly;
   * ``vacuous``: the proof holds as for a certified claim, and its vacuity is derived
     again (:mod:`.rederive`: a constant function, or no witness point found by the
     certifier's search); a set with a point is certified, not vacuous: rejected;
   * ``undecided``: nothing is claimed, but a refutation could hide behind it: the seeded
     counterexample search that a cold run makes before it ends undecided is made again
     (:mod:`.rederive`, with the model's search box), and a point found rejects the file.

   The ``claim`` and ``reason`` texts of certified and refuted claims are regenerated
   from the data and must match; an undecided claim's reason cannot be, and is not shown.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

from ..claims.conditions import Condition
from ..claims.proofs import BadRecord, Check, check_references, judge
from ..hybrid.system import PolySystem
from ..poly.polynomial import Poly
from .schema import CertificateInputError, check_format, load_strict, violations

if TYPE_CHECKING:
    from ..decide.single import Settings
    from .binding import Regenerated

STANDALONE_WARNING = ("STANDALONE: only the file's internal consistency was checked; nothing "
                      "ties its system, functions or claims to any model")


@dataclass
class Verification:
    """The outcome of re-checking a certificate file: one check per claim (or the error
    that stopped the reading)."""

    checks: list[Check] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    standalone: bool = False
    notes: list[str] = field(default_factory=list)
    #: the model the file names was rebuilt and compared (``False``: standalone, or the
    #: rebuild failed, so nothing ties the file to a model)
    rebuilt: bool = False

    @property
    def error(self) -> str:
        return "; ".join(self.errors)

    @property
    def ok(self) -> bool:
        return not self.errors and bool(self.checks) and all(c.ok for c in self.checks)

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self.checks:
            key = c.verdict if c.ok else "failed"
            out[key] = out.get(key, 0) + 1
        return out


# -- the whole file -----------------------------------------------------------------------------
def verify_data(data: object, standalone: bool = False, where: str = "certificate",
                trust_model: bool = False) -> Verification:
    """Verify a parsed certificate (raises :class:`CertificateInputError` if it is none)."""
    check_format(data, where)
    out = Verification(standalone=standalone)
    out.errors = violations(data)
    if out.errors:
        return out
    assert isinstance(data, dict)
    try:
        system = PolySystem.from_json(data["system"])
    except ValueError as exc:
        out.errors.append(f"certificate.system: {exc}")
        return out
    functions = {f: {m: Poly.from_json(system.nx, p) for m, p in per.items()}
                 for f, per in data["functions"].items()}
    conds: dict[str, Condition] = {}
    # only a file that passed the schema loads the searches (scipy): a refusal is quick
    from ..decide.single import Settings

    rebuilt, why = (None, "") if standalone else rebuild(data.get("origin"), trust_model)
    st = Settings(box=None if rebuilt is None else rebuilt[3])  # the certifier's search box
    for rec in data["conditions"]:
        cid = rec["id"]
        try:
            cond = Condition.from_json(rec["condition"], system.nx)
            conds[cid] = cond
            if cond.id != cid:
                raise BadRecord(f"id {cid!r} does not match its condition {cond.id!r}")
            check_references(cond, system)
            if rec["claim"] != cond.claim():
                raise BadRecord(f"claim text {rec['claim'][:60]!r} is not the condition's claim "
                           f"({cond.claim()[:60]!r})")
        except (BadRecord, ValueError) as exc:
            out.checks.append(Check(cid, rec["status"], False, str(exc)))
            continue
        out.checks.append(rederived(judge(rec, cond, system, functions), rec, cond, system,
                                    functions, st))
    if rebuilt is not None:
        out.rebuilt = True
        out.errors += bind(data, system, functions, conds, rebuilt, out.notes)
    elif not standalone:
        out.errors.append(why)
    return out


def rebuild(origin: object, trust_model: bool = False) -> tuple[Regenerated | None, str]:
    """The model ``origin`` names, built again (:func:`certify.sos.files.binding.regenerate`),
    or ``None`` and why not."""
    from .binding import regenerate

    if not isinstance(origin, Mapping):
        return None, ("the certificate names no model (no origin), so nothing ties it to a "
                      "system; `symhop verify --standalone` checks its internal consistency "
                      "only")
    try:
        return regenerate(origin, trust_model), ""
    except ValueError as exc:
        return None, f"origin: cannot rebuild the model it names: {exc}"


def rederived(check: Check, rec: Mapping[str, Any], cond: Condition, system: PolySystem,
              functions: Mapping[str, Mapping[str, Poly]], st: Settings) -> Check:
    """``check`` of a ``vacuous`` or ``undecided`` record, once its verdict is derived
    again (:mod:`.rederive`): failed if a proof, a point or a refutation says otherwise."""
    from dataclasses import replace

    from ..claims.rederive import undecided_problem, vacuity_problem

    if not check.ok or check.status not in ("vacuous", "undecided"):
        return check
    if check.status == "vacuous":
        why, _ = vacuity_problem(rec, cond, system, functions, st.box)
        done = "proof checked, vacuity derived again"
    else:
        why, searched = undecided_problem(cond, system, functions,
                                          replace(st, cone=str(rec["cone"])))
        done = ("nothing claimed; the counterexample search found no point again" if searched
                else check.reason)
    if why:
        return Check(check.id, check.status, False, why)
    return Check(check.id, check.status, True, done, check.status)


def bind(data: Mapping[str, Any], system: PolySystem, functions: Mapping[str, Mapping[str, Poly]],
         conds: Mapping[str, Condition], rebuilt: Regenerated, notes: list[str]) -> list[str]:
    """Differences between the file and its model, ``rebuilt`` (one message each)."""
    from .binding import compare
    from .certificate import source_digest

    origin = data["origin"]
    ref_system, ref_functions, ref_conds, _ = rebuilt
    if origin["code"]["source"] != source_digest():
        notes.append("written by other certifier code (source digest differs); the claims "
                     "were re-derived from the model, so this does not matter to the verdict")
    cones = {rec["cone"] for rec in data["conditions"]}
    errors = [f"claims use the cone {c!r}, the origin says {origin['cone']!r}"
              for c in sorted(cones - {origin["cone"]})]
    return errors + compare(system, functions, conds, ref_system, ref_functions, ref_conds)


def verify_file(path: str | Path, standalone: bool = False,
                trust_model: bool = False) -> Verification:
    """Verify a certificate file; :class:`CertificateInputError` if it cannot be one."""
    p = Path(path)
    if p.is_dir():
        raise CertificateInputError(f"{path} is a directory, not a certificate file")
    try:
        text = p.read_text(encoding="utf-8-sig")  # a byte-order mark is no content
    except FileNotFoundError:
        raise CertificateInputError(f"{path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CertificateInputError(f"cannot read {path}: {exc}") from None
    data, dup = load_strict(text, str(path))
    check_format(data, str(path))
    if dup:
        return Verification(errors=dup, standalone=standalone)
    return verify_data(data, standalone, str(path), trust_model)
