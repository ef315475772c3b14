"""What the two HTML pages show: the configurator's form fields and page configuration, and the
API reference read from the OpenAPI document. The routes render them through the shared jinja2
environment (:mod:`pibrick.server.rendering.templates`).
"""

from __future__ import annotations

import json
from typing import Any

from pibrick.core import __version__
from pibrick.core.config.configuration import ModuleKind
from pibrick.core.estimation.tyres import LEGO_TYRE, TYRE_TYPES

from .configurations import presets as svc_presets

__all__ = [
    "MODULE_FIELDS",
    "POLL_INTERVAL_MS",
    "SELECT_OPTIONS",
    "TOP_FIELDS",
    "TRUCK_FIELDS",
    "api_reference",
    "configurator_page",
]

#: Poll interval of the page while a configuration is open, ms: a drag in the scene shows its new
#: numbers on the page within about 100 ms + two round trips + the analysis (bench/bench_page.py);
#: polling the store (not the process) works across replicas.
POLL_INTERVAL_MS = 100

# (path in the configuration, label with unit, input kind, optional -> blank means null, help)
#: Top-level fields of the form.
TOP_FIELDS: tuple[tuple[str, str, str, bool, str], ...] = (
    ("name", "Name", "text", False, ""),
    ("length_scale", "Length scale k_l [full/LEGO]", "number", True, "blank: the default from the wheel diameter"),
    ("test_speed_mps", "Test speed [m/s]", "number", False, "full-size speed of the headline manoeuvre"),
    ("steer_deg", "Steer angle [deg]", "number", False, "first-axle road-wheel angle, positive left"),
)
#: Truck fields of the form.
TRUCK_FIELDS: tuple[tuple[str, str, str, bool, str], ...] = (
    ("truck.name", "Truck name", "text", False, ""),
    ("truck.mass_kg", "Mass [kg]", "number", False, ""),
    ("truck.yaw_inertia_kgm2", "Yaw inertia [kg m^2]", "number", True, "blank: estimated"),
    ("truck.cog_station_m", "CoG station [m]", "number", False, "rearward from the first axle"),
    ("truck.tyre", "Tyre law", "select", False, "the tyre law of estimated axle stiffnesses"),
    ("truck.cornering_coefficient_per_rad", "Cornering coefficient [1/rad]", "number", False,
     "axle stiffness per unit axle load, used by the linear tyre law only"),
    ("truck.wheel_diameter_m", "Wheel diameter [m]", "number", False, ""),
    ("truck.chassis_length_m", "Chassis length [m]", "number", False, ""),
    ("truck.front_overhang_m", "Front overhang [m]", "number", False, "chassis ahead of the first axle"),
    ("truck.track_width_m", "Track width [m]", "number", False, ""),
)
#: Per-module fields (rendered by app.js, ids ``f-modules-<i>-<field>``).
MODULE_FIELDS: tuple[tuple[str, str, str, bool, str], ...] = (
    ("kind", "Kind", "select", False, ""),
    ("id", "Id", "text", False, ""),
    ("station_m", "Station [m]", "number", False, "rearward from the first axle"),
    ("steer_ratio", "Steer ratio [-]", "number", False, "0 = rigid"),
    ("cornering_stiffness_n_per_rad", "Cornering stiffness [N/rad]", "number", True, "blank: estimated"),
    ("tandem_spread_m", "Tandem spread [m]", "number", False, "tandem_drive only"),
    ("ballast_g", "Ballast [g]", "number", False, "ballast only"),
)


def _field_id(path: str) -> str:
    return "f-" + path.replace(".", "-")


#: Choices of the select fields: ``path -> ((value, label), ...)``.
SELECT_OPTIONS: dict[str, tuple[tuple[str, str], ...]] = {
    "truck.tyre": tuple((t.id, f"{t.name} (load-dependent)") for t in TYRE_TYPES.values() if t.id != LEGO_TYRE.id)
    + (("linear", "linear: C = coefficient x axle load"),),
}


def _fields(spec: tuple[tuple[str, str, str, bool, str], ...]) -> list[dict[str, Any]]:
    return [
        {"path": p, "id": _field_id(p), "label": label, "kind": kind, "optional": optional, "help": help_,
         "options": SELECT_OPTIONS.get(p, ())}
        for p, label, kind, optional, help_ in spec
    ]


def configurator_page(scene: dict[str, Any]) -> dict[str, Any]:
    """The template variables of the configurator page; ``scene`` is where the 3D scene runs
    (``{"running", "port", "url"}``)."""
    presets = svc_presets()
    config_js = {
        "pollIntervalMs": POLL_INTERVAL_MS,
        "moduleKinds": [k.value for k in ModuleKind],
        "moduleFields": _fields(MODULE_FIELDS),
        "scene": scene,
    }
    return {
        "presets": presets,
        "version": __version__,
        "top_fields": _fields(TOP_FIELDS),
        "truck_fields": _fields(TRUCK_FIELDS),
        "module_kinds": config_js["moduleKinds"],
        "scene": config_js["scene"],
        "page_config": json.dumps(config_js).replace("<", "\\u003c"),
    }


# -- the API reference ---------------------------------------------------------------------------


def _ref_name(schema: dict[str, Any]) -> str:
    ref = schema.get("$ref", "")
    return ref.rsplit("/", 1)[-1] if ref else ""


def _type_text(schema: dict[str, Any]) -> str:
    if not isinstance(schema, dict):
        return ""
    if "$ref" in schema:
        return _ref_name(schema)
    for key in ("anyOf", "oneOf"):
        if key in schema:
            return " | ".join(_type_text(x) for x in schema[key])
    typ = schema.get("type", "")
    if typ == "array":
        return f"[{_type_text(schema.get('items', {}))}]"
    if typ == "object" and "additionalProperties" in schema:
        return f"{{str: {_type_text(schema['additionalProperties'])}}}"
    if "enum" in schema:
        return " | ".join(json.dumps(v) for v in schema["enum"])
    if "const" in schema:
        return json.dumps(schema["const"])
    return str(typ or "any")


def _constraints(schema: dict[str, Any]) -> str:
    parts = []
    for key, sym in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<"),
                     ("minLength", "min length"), ("maxLength", "max length"), ("minItems", "min items"),
                     ("maxItems", "max items"), ("pattern", "pattern")):
        if key in schema:
            parts.append(f"{sym} {schema[key]}")
    return ", ".join(parts)


def _operation(path: str, method: str, op: dict[str, Any]) -> dict[str, Any]:
    body = op.get("requestBody", {}).get("content", {}).get("application/json", {}).get("schema", {})
    return {
        "method": method.upper(),
        "path": path,
        "summary": op.get("summary", ""),
        "description": op.get("description", ""),
        "tags": op.get("tags", []),
        "parameters": [
            {
                "name": p.get("name"),
                "in": p.get("in"),
                "required": p.get("required", False),
                "type": _type_text(p.get("schema", {})),
                "constraints": _constraints(p.get("schema", {})),
            }
            for p in op.get("parameters", [])
        ],
        "body": _type_text(body) if body else "",
        "responses": [
            {
                "status": code,
                "description": r.get("description", ""),
                "type": ", ".join(
                    f"{mt}: {_type_text(c.get('schema', {}))}" if c.get("schema") else mt
                    for mt, c in r.get("content", {}).items()
                ),
            }
            for code, r in op.get("responses", {}).items()
        ],
    }


def _schema(name: str, sch: dict[str, Any]) -> dict[str, Any]:
    required = set(sch.get("required", []))
    fields = [
        {
            "name": fname,
            "type": _type_text(fs),
            "required": fname in required,
            "constraints": _constraints(fs) or _constraints(next(iter(fs.get("anyOf", [{}])), {})),
            "description": fs.get("description", ""),
            "default": json.dumps(fs["default"]) if "default" in fs else "",
        }
        for fname, fs in sch.get("properties", {}).items()
    ]
    alt = _type_text(sch) if not fields else ""
    return {"name": name, "description": sch.get("description", ""), "fields": fields, "alt": alt}


def api_reference(spec: dict[str, Any]) -> dict[str, Any]:
    """The template variables of the API reference page, from an OpenAPI document."""
    operations = [
        _operation(path, method, op) for path, item in spec.get("paths", {}).items() for method, op in item.items()
    ]
    schemas = [_schema(name, sch) for name, sch in sorted(spec.get("components", {}).get("schemas", {}).items())]
    return {
        "title": spec.get("info", {}).get("title", "API"),
        "version": spec.get("info", {}).get("version", ""),
        "operations": operations,
        "schemas": schemas,
    }
