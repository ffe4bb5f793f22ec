"""Identification of the arm's dynamics, offline (method.md §3).

:mod:`.excitation_limits`, :mod:`.excitation_quality` and :mod:`.excitation_design` (the
excitation trajectory's design), :mod:`.signal_processing` (zero-phase filtering and
differentiation) and :mod:`.least_squares` (the base parameters from a recorded run).
"""
