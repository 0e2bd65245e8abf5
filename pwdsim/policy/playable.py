"""Which profiles a policy file can play: sessions, without a caregiver (for now)."""

from __future__ import annotations

from pwdsim.errors import SettingsError


def check_playable(profile, what: str = "export a policy") -> None:
    """``SettingsError`` unless a policy file can play ``profile``: it needs sessions
    (``dynamics``), and no caregiver (a policy file and a log have no call action yet)."""
    if profile.dynamics is None:
        raise SettingsError(f"profile {profile.name!r} has no dynamics: a policy file is a "
                            "strategy for sessions of several turns (docs/sessions.md); "
                            f"{what} on a session profile such as moderate-sessions")
    if getattr(profile, "caregiver", None) is not None:
        raise SettingsError(f"profile {profile.name!r} has a caregiver, and a policy file has "
                            "no call action yet (nor a log a column for one): "
                            f"{what} on the profile without its caregiver section "
                            "(docs/caregiver.md)")
