"""rcstream: the driver developer's tools on command streams captured by ``rchal.capture``.

Reading, decoding (registers by field, memory by record through a shadow model of the
CONFIG base addresses in force), JSON Lines export and import, replay on any device URL,
diff, and the ``rcstream`` console script (``rcstream.cli``). This package imports only
``rchal`` (and numpy, zstandard, Pillow): it sits beside the HAL, below nothing.
"""
