"""shoreviz: correct a drone camera's attitude by matching an ENC shoreline to photo edges."""

__version__ = "0.1.0"
