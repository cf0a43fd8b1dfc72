"""Reference trajectories as pure functions of time (no ROS imports)."""

from trajectory_gen.profiles import (
    PROFILES,
    Chirp,
    MultiSine,
    Profile,
    ProfileError,
    SmoothStep,
    Step,
    ThesisSine,
    make_profile,
)

__all__ = ['PROFILES', 'Chirp', 'MultiSine', 'Profile', 'ProfileError', 'SmoothStep', 'Step',
           'ThesisSine', 'make_profile']
