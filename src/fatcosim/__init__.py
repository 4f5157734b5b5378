"""fatcosim: FAT adaptive force-tracking impedance control as an FMI co-simulation."""

__version__ = "0.1.0"
