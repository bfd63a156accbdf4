"""Bulk calibration toolkit (issue 9): virtual angle-of-repose, draw-down and rotating-trough tests,
the heap-angle fit, parameter sweeps on Dask and the calibration report (docs/reference_dissertation.md section 5,
Table 4-3, Fig. 4-16). See docs/calibration.md."""
