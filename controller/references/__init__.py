"""The references the laws track, sampled in the bus cycle.

:mod:`.trajectory` (joint-space trajectories), :mod:`.cartesian_curve` and
:mod:`.cartesian_trajectory` (the paper's cases, by :mod:`.inverse_kinematics`),
:mod:`.fourier_excitation` and :mod:`.excitation_file` (identification's excitations), and
:mod:`.feasibility` (a reference checked against the arm's limits before a run).
"""
