"""The polynomial hybrid system a certificate is about, and its exact extraction.

:class:`~.system.PolySystem` (per mode the flow, domain and constraints; per guard the
guard function and reset) and :func:`~.system.from_hybrid`, which replays a
:class:`symhop.hybrid.HybridSystem`'s CasADi graphs on exact polynomials
(:mod:`.casadi_poly`).  How numbers are read is decided here, once
(:data:`~.casadi_poly.NUMBERS`: every double converted exactly to a rational).
"""

__all__: list[str] = []  # its modules are imported by name
