"""purl-gym: Gymnasium environments for the PURL-II mobile manipulator."""

__version__ = "0.1.0"
