"""Experiments, before and after the bus cycle: what to run, and the master's own scores.

:mod:`.spec` (an experiment made concrete: law, model, reference), :mod:`.master_report`
(what the master scores of a run by itself, from its encoders: :mod:`.tracking_scores`,
:mod:`.repeatability`, :mod:`.metrics`) and :mod:`.run_record` (what it leaves of a run for
the referee, who scores it against the plant's truth: :mod:`hil.referee`).
"""
