"""The flows: programs that run tools on the hardware the ``hdl`` package describes."""
