"""The ``hybridpm`` command line (:func:`main`), one module per group of sub-commands."""

from .main import main

__all__ = ["main"]
