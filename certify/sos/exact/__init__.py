"""From a solver's point to a proof: exact rounding and exact cone membership.

The rounding of a numerical solution to rationals that satisfy every identity exactly
(:mod:`.rounding`, with :mod:`.exactlin`'s exact linear algebra), the rounding on the
face of the cone a point lies on (:mod:`.face`, :mod:`.face_rounding`), exact squares
(:mod:`.squares`), and the exact tests of a Gram matrix in its cone (:mod:`.gram`: LDL^T
for SOS, diagonal dominance for DSOS and SDSOS).
"""

__all__: list[str] = []  # its modules are imported by name
