"""swarmsearch: collaborative mapping and search by autonomous rotorcraft."""

__version__ = "0.2.0"
