"""The exact form (sympy ``srepr``) of every derivation and Kane result the audit uses, as JSON.

    python tools/symbolic_forms.py FILE

Run it before and after a change to analytic/'s symbolic code and ``diff`` the two files: no
difference means every expression is the same tree, so every audit residual (which evaluates
these expressions) is the same to the bit, not only the same function.
"""

from __future__ import annotations

import json
import sys

import sympy as sp

from analytic import derivation as d
from analytic import kane
from unicycle_mj.files import write_text

DERIVATIONS = (
    "generalized_forces",
    "derived_pseudo_accelerations",
    "derived_kinematics",
    "derived_contact_point",
    "derived_pole_velocity",
    "derived_path_transformation",
    "derived_path_frame_rates",
    "derived_nonlinear_path_system",
    "derived_linearisation",
    "reduced_lateral_system",
    "derived_gains",
    "derived_critical_pitch_rate",
)


def _form(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _form(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_form(v) for v in value]
    return sp.srepr(value)


def forms() -> dict[str, object]:
    """Name -> srepr of each result (nested lists and dicts for tuples and dicts)."""
    out: dict[str, object] = {name: _form(getattr(d, name)()) for name in DERIVATIONS}
    out["errata"] = _form([e.corrected_expr for e in d.errata()])
    for locked in (False, True):
        eqs = kane.kane_equations(locked)
        key = f"kane(locked={locked})"
        out[f"{key}.mass_matrix"] = _form(eqs.mass_matrix)
        out[f"{key}.forcing"] = _form(eqs.forcing)
        out[f"{key}.rates"] = _form(eqs.rates)
        out[f"{key}.contact_rates"] = _form(eqs.contact_rates)
        out[f"{key}.linearisation"] = _form(kane.kane_linearisation(locked))
        out[f"{key}.tilt_polynomial"] = _form(kane.tilt_characteristic_polynomial(locked).as_expr())
        out[f"{key}.critical_pitch_rate"] = _form(kane.kane_critical_pitch_rate(locked))
    out["kane.residual_lines"] = _form(kane.residual_lines(d.derived_pseudo_accelerations()))
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python tools/symbolic_forms.py FILE", file=sys.stderr)
        return 2
    write_text(argv[0], json.dumps(forms(), indent=0, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
