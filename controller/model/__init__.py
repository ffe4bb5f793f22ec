"""The controller's dynamic model: what the laws believe of the arm.

:mod:`.dynamics_model` (the nominal CAD model, pinocchio), :mod:`.identified_model` (the
model identified through the rig, and its file), :mod:`.regressor` and
:mod:`.base_parameters` (the parameterisation both share) and :mod:`.model_choice`
(``--model``).
"""
