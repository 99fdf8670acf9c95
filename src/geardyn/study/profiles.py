"""The built-in studies (package data ``geardyn/study/profiles/*.toml``).

``quick`` reproduces every part of the seed study at reduced resolution (a few minutes on two
cores); ``full`` at the seed's resolution (Figure 1 with dOmega = 0.001, 400 x 400 basins).
"""

from __future__ import annotations

from importlib import resources

from .spec import SpecError, Study, load_text

PROFILES = ("quick", "full")


def profile_text(name: str) -> str:
    """The TOML text of the built-in study ``name``."""
    if name not in PROFILES:
        raise SpecError(f"unknown profile {name!r}; profiles are {', '.join(PROFILES)}")
    return (resources.files("geardyn.study") / "profiles" / f"{name}.toml").read_text("utf-8")


def load_profile(name: str) -> Study:
    """The built-in study ``name`` (``quick`` or ``full``), validated."""
    return load_text(profile_text(name), f"<built-in profile {name}>")
