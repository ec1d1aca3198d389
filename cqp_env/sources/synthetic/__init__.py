"""The simulated KITTI world: a procedural street observed by a KITTI-like camera and HDL-64E scanner.

>>> from cqp_env.sources.synthetic import SyntheticDrive, available_profiles
>>> "urban-traffic" in available_profiles()
True
"""
from .profile import Profile, ProfileError, available_profiles, load_profile
from .world import WORLD_VERSION, SyntheticDrive

__all__ = ["Profile", "ProfileError", "SyntheticDrive", "WORLD_VERSION", "available_profiles", "load_profile"]
