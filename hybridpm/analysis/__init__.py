"""Analyses over the workspace: limits and leg interference, workspaces, accuracy, the
Stewart comparison and design studies.

- :mod:`.limits`: the limits model (joints, actuators, leg interference), detailed and lean.
- :mod:`.workspace`: constant-orientation and orientation workspaces, accuracy, studies.
"""
