"""CF attributes (``units``, ``long_name``) for every variable and coordinate of a dataset.

:func:`cf_attributes` is the one place that decides them; the sweep's NetCDF writer
applies them (:func:`with_cf_attributes`). Units are UDUNITS strings, as the CF
conventions require (cf-xarray and pint read them): ``"1"`` for dimensionless
quantities (the nondimensional groups, t*, counts, flags), ``"percent"`` for FIT values,
``"s"`` for times in seconds. What a bare ``"1"`` stands for (t* = t/T_s, a face name)
goes into ``comment``.
"""

from __future__ import annotations

__all__ = ["CONVENTIONS", "cf_attributes", "with_cf_attributes"]

#: Value of the global ``Conventions`` attribute.
CONVENTIONS = "CF-1.10"

# symhyd's informal unit labels -> (UDUNITS unit, comment).
_UNITS = {
    "": ("1", ""),
    "1": ("1", ""),
    "%": ("percent", ""),
    "1 (t*)": ("1", "nondimensional time t* = t / T_s"),
}

#: Explicit entries for variables whose existing attributes do not say enough.
_KNOWN = {
    "exists": {"comment": "1 = the state stayed in Omega, 0 = it left"},
    "escape_reason": {"comment": "name of the face of Omega; empty if the state stayed inside"},
    "steps": {"comment": "a count"},
    "rhs_evals": {"comment": "a count"},
}


def cf_attributes(ds) -> dict[str, dict[str, str]]:
    """``{name: {"units": ..., "long_name": ..., ["comment": ...]}}`` for every variable and
    coordinate of ``ds``.

    The long name is the variable's own (``long_name`` or ``description``), else its name
    in words; the unit is its declared one translated to UDUNITS (``"%"`` -> ``"percent"``,
    informal labels such as ``"1 (t*)"`` -> ``"1"`` with a comment), else ``"1"``.
    """
    out: dict[str, dict[str, str]] = {}
    for name in list(ds.coords) + list(ds.data_vars):
        attrs = ds[name].attrs
        raw = str(attrs.get("units", ""))
        units, comment = _UNITS.get(raw, (raw, ""))
        entry = {
            "units": units,
            "long_name": str(
                attrs.get("long_name") or attrs.get("description") or name.replace("_", " ")
            ),
        }
        comment = _KNOWN.get(name, {}).get("comment", comment)
        if comment:
            entry["comment"] = comment
        out[name] = entry
    return out


def with_cf_attributes(ds):
    """A shallow copy of ``ds`` with :func:`cf_attributes` applied and ``Conventions`` set."""
    ds = ds.copy()
    for name, attrs in cf_attributes(ds).items():
        ds[name].attrs.update(attrs)
    ds.attrs["Conventions"] = CONVENTIONS
    return ds
