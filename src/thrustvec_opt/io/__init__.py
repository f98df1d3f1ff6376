"""Files for the actuators: the setpoint files (``setpoints``: CSV, JSON and NPZ with a
checksum over metadata and data, written atomically, refused on any limit violation, read
back bit for bit).

May import: ``errors``, ``util``, ``model``.
"""
