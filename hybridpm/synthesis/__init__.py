"""Structural synthesis of parallel manipulators (thesis chapter 3, CASSoM): :mod:`.cassom`."""

from .cassom import Structure, enumerate_structures, mobility, synthesize

__all__ = ["Structure", "enumerate_structures", "mobility", "synthesize"]
