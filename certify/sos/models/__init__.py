"""The claims made about a model, and the origin that names it in a certificate.

For a model whose closed loop is polynomial: the list of claims, the functions they are
about and how a certificate names the model so that ``symhop verify`` can rebuild it.
"""

__all__: list[str] = []  # its modules are imported by name
