"""Certificate files: their schema, writing and reading, and verification.

The declared schema and its strict parser with limits on every size (:mod:`.schema`),
the atomic writer and the code digest (:mod:`.certificate`), the binding of a file to
the model it names, rebuilt and compared (:mod:`.binding`), and ``symhop verify``'s
check of a whole file (:mod:`.verify`).
"""

__all__: list[str] = []  # its modules are imported by name
