"""rodsweep: parameter sweeps for planar Kirchhoff rods animated by follower forces."""

__version__ = "0.1.0"
