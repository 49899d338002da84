"""Design tuning: search a rule file's membership parameters, scales and consequents with Optuna,
each trial evaluated on the study engine (`fuzzycloth tune FILE`)."""
