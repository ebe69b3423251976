"""Transports, one module per URL scheme, each declaring its ``SCHEME`` (``rchal.registry``).

They are found through the ``rcsdk.transports`` entry point group, not imported here, so a
URL imports only the module of its own scheme.
"""
