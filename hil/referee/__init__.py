"""The experiment's referee: each run scored against the plant's ground truth.

:mod:`.referee` (a master's record of a run completed with the truth's scores),
:mod:`.plant_history` (the truth, asked of a running plant), :mod:`.truth_scores`,
:mod:`.stop_report` and :mod:`.identification_truth` (an identified model against the
parameters the plant simulates).
"""
