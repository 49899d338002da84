"""Scene configs (`configs/*.yaml`) and runs: config -> plant + stepper -> outputs."""
