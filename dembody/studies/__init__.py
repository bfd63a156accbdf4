"""Studies: functions that build a simulation, run it and return a result object."""
