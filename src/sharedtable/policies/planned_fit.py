"""Fitted constants of the planned robot's models (written by ``scripts/fit_planner_models.py``
on the tuning set ``random:50:1``; do not edit by hand: re-run the script).

The fit's report is in ``docs/planners.md``.
"""

TUNING_SET = "random:50:1"
ROBOT_TRAVEL_SCALE = 0.9761
HUMAN_TRAVEL_SCALE = 1.0112
CONFLICT_STOPS = (0.4138, 1.1553)  # mean stops per turn without / with a predicted conflict
SURROGATE_SCALE_M = 0.15
SURROGATE_COEF = (-0.9526, 0.8572, 0.2910, 0.3637, 0.6670)
