"""Exporters of crossing tables: CSV matrices, JSON, C99 (float and int16), ASAM DCM.

:func:`lookup` is the reference interpolation whose semantics the C code
implements exactly (bilinear, clamped, non-finite inputs return the fallback).
"""

from surrogate.export.interp import (
    POLICY_CODES,
    Quantised,
    lookup,
    lookup_policy,
    policy_codes,
    quantise,
)
from surrogate.export.writers import (
    FORMATS,
    JSON_SCHEMA_VERSION,
    c_sources,
    dcm_text,
    export_table,
    fallbacks,
    table_dict,
)

__all__ = [
    "lookup",
    "lookup_policy",
    "policy_codes",
    "POLICY_CODES",
    "quantise",
    "Quantised",
    "FORMATS",
    "JSON_SCHEMA_VERSION",
    "export_table",
    "c_sources",
    "dcm_text",
    "table_dict",
    "fallbacks",
]
