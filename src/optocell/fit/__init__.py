"""Fitting the model to data: the curve readers (:mod:`.data`, :mod:`.table`, :mod:`.columns`),
the baseline and l_p (:mod:`.baseline`), the photoactivation fit and its statistics, drift,
diagnostics and model selection, the paper's presets (:mod:`.presets`) and the result files
(:mod:`.outputs`). Import the names from their modules; the package offers none of its own.
"""

__all__ = []
