"""Fit quality against stated noise: chi-square per degree of freedom.

With every residual whitened by its channel's stated sigma, the cost at the fit is a
chi-square with N - p degrees of freedom (N samples used, p free parameters) when the
model is right and the sigmas true: chi^2 / (N - p) is then 1 give or take
sqrt(2 / (N - p)) (the chi-square distribution's spread per degree of freedom).
Far above 1 means the model or the data do not match (a wrong sigma, a sensor bias,
a missing effect) or the fit ended in a local minimum; the converged status says only
that the solver reached the minimum it was in. "Far" is WARN_SPREADS spreads above 1
and at least WARN_RATIO. Pure computation.
"""

import math

WARN_RATIO = 2.0
"""chi^2 / (N - p) above this (and WARN_SPREADS spreads above 1) is warned of."""
WARN_SPREADS = 5.0
"""... and above 1 + this x sqrt(2 / (N - p)), so that a few samples' chance does not warn."""
ADVICE = ("check each channel's sigma and unit, look at the residuals for a bias or a drift, "
          "or try more starts (--multistart N): the fit may have ended in a local minimum")


def fit_quality(chi_square: float, samples: int, parameters: int) -> dict:
    """result.json's fit_quality: chi-square, its degrees of freedom, the ratio, the spread
    expected of it, and a warning (None when the ratio is within reach of 1)."""
    freedom = samples - parameters
    if freedom <= 0:
        return {"chi_square": chi_square, "samples": samples, "parameters": parameters,
                "degrees_of_freedom": freedom, "per_degree_of_freedom": None, "expected_spread": None,
                "warning": f"{samples} samples for {parameters} free parameters: no degree of freedom left "
                           "to judge the fit by"}
    ratio = chi_square / freedom
    spread = math.sqrt(2.0 / freedom)
    warning = None
    if not math.isfinite(ratio) or ratio > max(WARN_RATIO, 1.0 + WARN_SPREADS * spread):
        warning = (f"chi-square per degree of freedom {ratio:.3g} is far above 1 (expected 1 +- {spread:.2g}): "
                   f"the model or the data do not match the stated noise; {ADVICE}")
    return {"chi_square": chi_square, "samples": samples, "parameters": parameters, "degrees_of_freedom": freedom,
            "per_degree_of_freedom": ratio, "expected_spread": spread, "warning": warning}


def quality_line(quality: dict) -> str:
    """The fit quality as one printed line (with a robust loss, its cost in place of chi-square)."""
    name = "chi-square"
    if quality.get("loss"):
        name = (f"chi-square of the samples within {quality['outlier_sigma']:g} sigma ({quality['loss']} loss; "
                f"{quality['outliers_excluded']} beyond)")
    if quality["per_degree_of_freedom"] is None:
        return f"fit quality: {name} {quality['chi_square']:.6g}; {quality['warning']}"
    return (f"fit quality: {name} {quality['chi_square']:.6g} over {quality['degrees_of_freedom']} degrees of "
            f"freedom ({quality['samples']} samples - {quality['parameters']} parameters): "
            f"{quality['per_degree_of_freedom']:.3g} per degree of freedom (noise of the stated sigma alone "
            f"gives 1 +- {quality['expected_spread']:.2g})")
