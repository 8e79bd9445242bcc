"""Identification: material models from impact measurements.

Inverses of the closed forms, the least-squares fitting engine, the model
families, the linearity test and the Table 1 fits.

Modules: ``inverse`` (closed-form inverses), ``engine`` (FitParam, least squares),
``data`` (TraceData), ``families`` (FAMILIES, family_of, guess), ``fitting`` (fit,
FitResult), ``ringing`` (the sensor ringing as a nuisance term of a fit),
``diagnostics`` (residual autocorrelation, effective N), ``intervals``
(covariance, profile, bootstrap and MCMC intervals, flags), ``selection`` (select,
Selection), ``linearity`` (linearity_test), ``table1`` (fit_summary, table1_fits),
``recovery`` (synthetic traces of known truth for recovery studies).
"""
from .data import TraceData
from .engine import FitParam
from .families import FAMILIES, Family, family_of, guess
from .fitting import FitResult, fit
from .inverse import (half_period_kelvin_voigt, kelvin_voigt_eta, kelvin_voigt_from_contact,
                      maxwell_from_contact, maxwell_zeta)
from .linearity import LinearityTest, linearity_test
from .ringing import ringing_term
from .selection import NESTED, Selection, contains, select
from .table1 import (TABLE1_MODELS, TABLE1_QUANTITIES, SummaryFit, Table1Fits, fit_summary,
                     table1_fits)

__all__ = ["kelvin_voigt_eta", "maxwell_zeta", "kelvin_voigt_from_contact",
           "maxwell_from_contact", "half_period_kelvin_voigt", "FitParam", "Family",
           "FAMILIES", "family_of", "TraceData", "FitResult", "guess", "fit",
           "LinearityTest", "linearity_test", "SummaryFit", "fit_summary", "Table1Fits",
           "table1_fits", "TABLE1_MODELS", "TABLE1_QUANTITIES", "select", "Selection",
           "NESTED", "contains", "ringing_term"]
