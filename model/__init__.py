"""The specification of the fxshade lobe unit: formats, configuration, bit-accurate model,
float references, operation counts and error measurement. No HDL here."""

__version__ = __import__("importlib.metadata").metadata.version("fxshade")

from .fixed import FixedFormat, Rounding, requantize, check_codes
from .config import DatapathConfig, Stage, Normalization, NormKind, Pipeline, Multiplication
from .datapath import evaluate
from .reference import (blinn, phong, schlick, lyon, seed, seed_exact, seed_norm, blinn_norm,
                        blinn_exact_norm)
from .opcount import OpCount, OPERATION_COUNTS, operation_count
from .error import ErrorBound, error_ulp, error_bound, lit_inputs

__all__ = [
    "FixedFormat", "Rounding", "requantize", "check_codes",
    "DatapathConfig", "Stage", "Normalization", "NormKind", "Pipeline", "Multiplication",
    "evaluate",
    "blinn", "phong", "schlick", "lyon", "seed", "seed_exact", "seed_norm", "blinn_norm",
    "blinn_exact_norm",
    "OpCount", "OPERATION_COUNTS", "operation_count",
    "ErrorBound", "error_ulp", "error_bound", "lit_inputs",
]
