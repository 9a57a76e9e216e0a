"""Analyses over the workspace: limits and leg interference, workspaces, accuracy, the
Stewart comparison, stiffness and design studies.

- :mod:`.limits`: the limits model (joints, actuators, leg interference), detailed and lean.
- :mod:`.workspace`: constant-orientation and orientation workspaces, accuracy, studies.
- :mod:`.elastic`, :mod:`.stiffness`, :mod:`.compliance`, :mod:`.deflection`,
  :mod:`.stiffness_views`: the platform on elastic actuators (kernel in
  :mod:`.stiffness_kernel`): stiffness matrices, principal stiffnesses and ellipsoids,
  deflections under a load, the live readout and stiffness maps.
"""
