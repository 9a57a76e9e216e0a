"""The hybridpm browser application (viser)."""
