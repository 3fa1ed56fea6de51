"""The TOML reader of vehicle specs: files -> :class:`modelgen.spec.VehicleSpec`, validated.

Every check names the file, the key and what is wrong in one line (:class:`modelgen.spec.SpecError`);
the spec model itself (bodies, elements, variants, the structural hash) is :mod:`modelgen.spec`.
"""
from __future__ import annotations

import fnmatch
import hashlib
import math
from pathlib import Path

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

from .spec import (AXES, BALANCE_SOURCE, CONTACT_DEFAULTS, CONTACT_LAWS, COORDINATES, MAX_MAGNITUDE, VEHICLE_DIR,
                   WHEELSET_COORDINATES, _CONTACT_NEEDS, _NONNEGATIVE, _POSITIVE, Body, BrakeShoe, DiscBrake,
                   Drive, ForceElement, Param, SpecError, TrackSpec, Variant, VehicleSpec, Wheelset)
from .units import UnitError, parse_quantity


# loading


def builtin_names() -> list[str]:
    return sorted(p.stem for p in VEHICLE_DIR.glob("*.toml"))


def resolve(vehicle: str) -> Path:
    """Path of a built-in vehicle name or of a spec file."""
    path = Path(vehicle)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise SpecError(vehicle, "file", "no such spec file")
        return path
    builtin = VEHICLE_DIR / f"{vehicle}.toml"
    if not builtin.is_file():
        raise SpecError(vehicle, "vehicle", f"unknown vehicle (built-ins: {', '.join(builtin_names())}; or give a .toml file)")
    return builtin


TRACK_DIR = Path(__file__).parent / "tracks"


def load(vehicle: str) -> VehicleSpec:
    """Read and validate a built-in vehicle (by name) or a spec file (by path)."""
    path = resolve(vehicle)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(path, "toml", str(exc).split("\n")[0]) from None
    except UnicodeDecodeError:
        raise SpecError(path, "file", "not UTF-8 text") from None
    return _Reader(path, data).read()


def load_data(data: dict, path) -> VehicleSpec:
    """Read and validate a spec from TOML already parsed into ``data`` (e.g. a spec file that a
    study changed); ``path`` is the file it came from, named in errors."""
    return _Reader(Path(path), data).read()


_TOP = {"vehicle", "parameters", "templates", "bodies", "wheelsets", "force_elements", "brake_shoes", "disc_brakes",
        "drives", "variants"}
_BODY_FIELDS = {"mass": "mass", "inertia": "inertia", "position": "length"}
_WHEELSET_FIELDS = _BODY_FIELDS | {
    "rolling_radius": "length",
    "contact_half_distance": "length",
    "conicity": "dimensionless",
    "axle_load": "force",
}
#: wheelset fields a contact choice may need (see _CONTACT_NEEDS)
_CONTACT_FIELDS = {"f11": "force", "f22": "force", "friction": "dimensionless",
                   "polach_kA": "dimensionless", "polach_kS": "dimensionless",
                   "youngs_modulus": "pressure", "poisson_ratio": "dimensionless", "rail_crown_radius": "length",
                   "contact_damping": "slowness"}
_PROFILE_SETUP = {"gauge": "length", "rail_inclination": "dimensionless", "back_to_back": "length"}
_ELEMENT_FIELDS = {
    "spring_damper": {"stiffness": "stiffness", "damping": "damping"},
    "yaw_spring": {"stiffness": "rotational_stiffness", "damping": "rotational_damping"},
    "roll_spring": {"stiffness": "rotational_stiffness", "damping": "rotational_damping"},
}
_SHOE_FIELDS = {"force": "force", "lever": "length", "friction": "dimensionless"}
_DISC_FIELDS = {"friction_radius": "length", "caliper_force": "force", "lever_ratio": "dimensionless",
                "friction": "dimensionless", "faces": "dimensionless"}
_VECTOR_FIELDS = {"inertia", "position", "at"}


class _Reader:
    def __init__(self, path: Path, data: dict):
        self.path, self.data = path, data
        self.params: dict[str, Param] = {}

    def fail(self, key: str, reason: str):
        raise SpecError(self.path, key, reason)

    def name(self, value, key: str, what: str = "a name") -> str:
        """``value`` as a name (non-empty text), or a one-line error: names are looked up in
        tables and sets, where a list or a number would not even compare."""
        if not isinstance(value, str) or not value.strip():
            self.fail(key, f"expected {what} (text), got {value!r}")
        return value

    def table(self, obj, key: str) -> dict:
        if not isinstance(obj, dict):
            self.fail(key, f"expected a table, got {type(obj).__name__}")
        return obj

    def check_keys(self, obj: dict, key: str, allowed: set[str]):
        for k in obj:
            if k not in allowed:
                self.fail(f"{key}.{k}" if key else k, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    # -- quantities --------------------------------------------------------------------------
    def quantity(self, raw, key: str, kind: str, field_name: str) -> tuple[float, str]:
        source = ""
        if isinstance(raw, dict):
            self.check_keys(raw, key, {"value", "source"})
            if "value" not in raw:
                self.fail(key, "missing 'value'")
            raw, source = raw["value"], str(raw.get("source", ""))
        try:
            value = parse_quantity(raw, kind)
        except UnitError as exc:
            self.fail(key, str(exc))
        if not math.isfinite(value):
            self.fail(key, f"value is not finite, got {raw!r}")
        if abs(value) > MAX_MAGNITUDE:
            self.fail(key, f"{raw!r} is beyond {MAX_MAGNITUDE:g} in SI units, more than any railway quantity")
        if field_name in _POSITIVE and value <= 0:
            self.fail(key, f"must be positive, got {raw!r}")
        if field_name in _NONNEGATIVE and value < 0:
            self.fail(key, f"must not be negative, got {raw!r}")
        return value, source

    def add_param(self, name: str, kind: str, value: float, source: str, key: str = "") -> str:
        old = self.params.get(name)
        if old is None:
            self.params[name] = Param(name, kind, value, source)
        elif (old.kind, old.value) != (kind, value):  # a template's value is shared, never redefined
            self.fail(key or name, f"parameter '{name}' is defined twice with different values")
        return name

    def field(self, item: dict, template: dict | None, owner: str, tname: str | None, key: str,
              fname: str, kind: str, default=None, vector: bool | None = None, axes=AXES):
        """Parameter name(s) for one field: the item's own value, else its template's."""
        if fname in item:
            raw, pname, where = item[fname], owner, f"{key}.{fname}"
        elif template is not None and fname in template:
            raw, pname, where = template[fname], tname, f"templates.{tname}.{fname}"
        elif default is not None:
            raw, pname, where = default, owner, f"{key}.{fname}"
        else:
            self.fail(f"{key}.{fname}", "missing value")
        if (fname in _VECTOR_FIELDS) if vector is None else vector:
            values = raw["value"] if isinstance(raw, dict) and "value" in raw else raw
            source = raw.get("source", "") if isinstance(raw, dict) else ""
            if not isinstance(values, list) or len(values) != len(axes):
                self.fail(where, f"expected a list of {len(axes)} values ({', '.join(axes)})")
            names = []
            for axis, v in zip(axes, values):
                val, _ = self.quantity(v, f"{where}[{axis}]", kind, fname)
                names.append(self.add_param(f"{pname}.{fname}.{axis}", kind, val, str(source), where))
            return tuple(names)
        val, source = self.quantity(raw, where, kind, fname)
        return self.add_param(f"{pname}.{fname}", kind, val, source, where)

    def template_of(self, item: dict, key: str, kind: str) -> tuple[dict | None, str | None]:
        tname = item.get("template")
        if tname is None:
            return None, None
        tname = self.name(tname, f"{key}.template", "a template name")
        templates = self.data.get("templates", {})
        if tname not in templates:
            self.fail(f"{key}.template", f"no template '{tname}' in [templates]")
        t = self.table(templates[tname], f"templates.{tname}")
        if not isinstance(t.get("kind", kind), str) or t.get("kind", kind) != kind:
            self.fail(f"{key}.template", f"template '{tname}' is a {t.get('kind')}, not a {kind}")
        return t, tname

    # -- sections ----------------------------------------------------------------------------
    def read(self) -> VehicleSpec:
        d = self.data
        self.check_keys(d, "", _TOP)
        veh = self.table(d.get("vehicle", None) or self.fail("vehicle", "missing [vehicle] table"), "vehicle")
        self.check_keys(veh, "vehicle", {"name", "title", "ground", "default_variant"})
        name = self.name(veh.get("name") or self.fail("vehicle.name", "missing value"), "vehicle.name")
        ground = self.name(veh.get("ground", "ground"), "vehicle.ground", "a body name")

        gparams = self.table(d.get("parameters", {}), "parameters")
        self.check_keys(gparams, "parameters", {"speed", "gravity"})
        for pname, kind, default in (("speed", "speed", None), ("gravity", "acceleration", "9.81 m/s^2")):
            raw = gparams.get(pname, default)
            if raw is None:
                self.fail(f"parameters.{pname}", "missing value")
            val, src = self.quantity(raw, f"parameters.{pname}", kind, pname)
            if pname == "speed" and val <= 0:
                self.fail("parameters.speed", f"must be positive, got {raw!r}")
            self.add_param(pname, kind, val, src)

        for tname, t in self.table(d.get("templates", {}), "templates").items():
            self.table(t, f"templates.{tname}")

        bodies: dict[str, Body] = {}
        for section, cls, fields in (("bodies", Body, _BODY_FIELDS), ("wheelsets", Wheelset, _WHEELSET_FIELDS)):
            for bname, item in self.table(d.get(section, {}), section).items():
                key = f"{section}.{bname}"
                item = self.table(item, key)
                if bname in bodies or bname == ground:
                    self.fail(key, "body name used twice")
                if "." in bname or "*" in bname:
                    self.fail(key, "a body name may not contain '.' or '*'")
                extra = {"template", "flexible"} | ({"products", "hung_on"} if cls is Body
                                                    else set(_CONTACT_FIELDS) | {"contact"})
                self.check_keys(item, key, set(fields) | extra)
                tmpl, tname = self.template_of(item, key, "wheelset" if cls is Wheelset else "body")
                if tmpl is not None:
                    self.check_keys(tmpl, f"templates.{tname}", set(fields) | extra | {"kind"})
                vals = {f: self.field(item, tmpl, bname, tname, key, f, k) for f, k in fields.items()}
                if cls is Body and ("products" in item or "products" in (tmpl or {})):
                    vals["products"] = self.field(item, tmpl, bname, tname, key, "products", "inertia",
                                                  vector=True, axes=("xy", "yz", "zx"))
                if cls is Body and "hung_on" in item:
                    vals["hung_on"] = str(item["hung_on"])
                if "flexible" in item or "flexible" in (tmpl or {}):
                    vals["flexible"] = self.read_flexible(item.get("flexible", (tmpl or {}).get("flexible")),
                                                          f"{key}.flexible" if "flexible" in item
                                                          else f"templates.{tname}.flexible")
                if cls is Wheelset:
                    vals["contact"] = self.read_contact(item, tmpl, tname, key)
                    needed = {f for choice, value in vals["contact"].items()
                              for f in _CONTACT_NEEDS.get((choice, value), ())}
                    for f in _CONTACT_FIELDS:  # needed ones must be there; given ones are kept
                        if f in needed or f in item or f in (tmpl or {}):
                            vals[f] = self.field(item, tmpl, bname, tname, key, f, _CONTACT_FIELDS[f])
                bodies[bname] = cls(name=bname, **vals)
        if not bodies:
            self.fail("bodies", "a vehicle needs at least one body or wheelset")

        for b in bodies.values():
            if b.hung_on and not isinstance(bodies.get(b.hung_on), Wheelset):
                self.fail(f"bodies.{b.name}.hung_on", f"'{b.hung_on}' is not a wheelset of this vehicle")
        known = set(bodies) | {ground}
        elements = self.read_elements(known)
        shoes = self.read_shoes(bodies, known)
        discs = self.read_discs(bodies, known)
        drives = self.read_drives(bodies)
        self.unique_names(bodies, elements, shoes, discs, drives)
        variants = self.read_variants(bodies)
        default_variant = self.name(veh.get("default_variant", next(iter(variants))), "vehicle.default_variant",
                                    "a variant name")
        if default_variant not in variants:
            self.fail("vehicle.default_variant", f"no variant '{default_variant}'")
        title = veh.get("title", name)
        if not isinstance(title, str):
            self.fail("vehicle.title", f"expected text, got {title!r}")
        return VehicleSpec(name=str(name), title=title, file=str(self.path),
                           ground=ground, params=self.params, bodies=bodies, elements=elements,
                           shoes=shoes, variants=variants, default_variant=default_variant, discs=discs,
                           drives=drives)

    def read_flexible(self, raw, where: str) -> dict:
        """``flexible = { file = "disc.npz", modes = 6 }``: the body's reduced model
        (:mod:`modelgen.modal`, path relative to the spec) and how many of its modes to use
        (default: all).  The file is read and checked here, so a bad one fails on load."""
        from .modal import ModalFileError, read as read_modal

        raw = self.table(raw, where)
        self.check_keys(raw, where, {"file", "modes"})
        if not isinstance(raw.get("file"), str):
            self.fail(f"{where}.file", "missing value (a modal .npz file, see modelgen.modal)")
        path = (self.path.parent / raw["file"]).resolve()
        try:
            body = read_modal(path)
        except ModalFileError as exc:
            raise SpecError(self.path, f"{where}.file", str(exc)) from None
        n = raw.get("modes", body.n_modes)
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= body.n_modes:
            self.fail(f"{where}.modes", f"expected a whole number from 0 to {body.n_modes} (the file's modes), got {n!r}")
        return {"file": str(path), "sha256": body.sha256, "modes": n}
    def unique_names(self, bodies, elements, shoes, discs, drives) -> None:
        """Bodies, force elements, brake shoes, discs and drives share one name space: their
        parameters and outputs are named ``NAME.quantity``, so a force element named like a
        brake shoe (or a body) would mix two things under one name."""
        seen: dict[str, str] = {b: "body" for b in bodies}
        for section, kind, items in (("force_elements", "force element", elements), ("brake_shoes", "brake shoe", shoes),
                                     ("disc_brakes", "disc brake", discs), ("drives", "drive", drives)):
            for item in items:
                if item.name in seen:
                    self.fail(f"{section}.{item.name}", f"the name '{item.name}' is already a {seen[item.name]}'s "
                                                        "(names of bodies, elements, shoes, discs and drives must differ)")
                seen[item.name] = kind

    def read_contact(self, item: dict, tmpl: dict | None, tname: str | None, key: str) -> dict:
        """The structural contact choices of a wheelset: its own ``contact`` table, else its
        template's, else the defaults (linear creep with given coefficients on a cone)."""
        if "contact" in item:
            raw, where = item["contact"], f"{key}.contact"
        elif tmpl is not None and "contact" in tmpl:
            raw, where = tmpl["contact"], f"templates.{tname}.contact"
        else:
            return dict(CONTACT_DEFAULTS)
        raw = self.table(raw, where)
        self.check_keys(raw, where, set(CONTACT_DEFAULTS) | {"wheel_profile", "rail_profile"} | set(_PROFILE_SETUP))
        out = dict(CONTACT_DEFAULTS)
        for k, allowed in (("law", CONTACT_LAWS), ("creep_coefficients", ("given", "kalker")),
                           ("geometry", ("cone", "profiles")), ("normal", ("rigid", "elastic"))):
            if k in raw:
                if raw[k] not in allowed:
                    self.fail(f"{where}.{k}", f"unknown choice {raw[k]!r} (have: {', '.join(allowed)})")
                out[k] = raw[k]
        if out["geometry"] == "profiles":
            from .contact.profiles import BUILTIN_PROFILES

            for k in ("wheel_profile", "rail_profile"):
                if not isinstance(raw.get(k), str):
                    self.fail(f"{where}.{k}", "missing value (a built-in profile name or a profile file)")
                if raw[k] in BUILTIN_PROFILES:
                    out[k] = raw[k]
                    continue
                path = (self.path.parent / raw[k]).resolve()
                if not path.is_file():
                    self.fail(f"{where}.{k}", f"no such profile file '{raw[k]}' (built-ins: {', '.join(BUILTIN_PROFILES)})")
                out[k] = str(path)
                # the table follows the file: its content is part of the structure
                out[k + "_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
            for k, kind in _PROFILE_SETUP.items():
                if k not in raw:
                    self.fail(f"{where}.{k}", "missing value")
                out[k], _ = self.quantity(raw[k], f"{where}.{k}", kind, k)
        return out

    def read_elements(self, known: set[str]) -> list[ForceElement]:
        elements: list[ForceElement] = []
        raw = self.data.get("force_elements", [])
        if not isinstance(raw, list):
            self.fail("force_elements", "expected an array of tables [[force_elements]]")
        names: set[str] = set()
        for i, item in enumerate(raw):
            key = f"force_elements[{i}]"
            item = self.table(item, key)
            self.check_keys(item, key, {"name", "type", "template", "bodies", "at", "mirror", "stiffness", "damping",
                                        "clearance", "preload"})
            ename = self.name(item.get("name") or self.fail(f"{key}.name", "missing value"), f"{key}.name")
            if "." in ename or "*" in ename:
                self.fail(f"{key}.name", "an element name may not contain '.' or '*'")
            key = f"force_elements.{ename}"
            tmpl, tname = self.template_of(item, key, "force_element")
            if tmpl is not None:
                self.check_keys(tmpl, f"templates.{tname}", {"kind", "type", "stiffness", "damping", "preload"})
            etype = item.get("type", (tmpl or {}).get("type"))
            if not isinstance(etype, str) or etype not in _ELEMENT_FIELDS:
                self.fail(f"{key}.type", f"unknown element type {etype!r} (have: {', '.join(_ELEMENT_FIELDS)})")
            pair = item.get("bodies")
            if not (isinstance(pair, list) and len(pair) == 2):
                self.fail(f"{key}.bodies", "expected two body names")
            for b in pair:
                if not isinstance(b, str) or b not in known:
                    self.fail(f"{key}.bodies", f"unknown body '{b}'")
            if pair[0] == pair[1]:
                self.fail(f"{key}.bodies", "an element joins two different bodies")
            fields = _ELEMENT_FIELDS[etype]
            vec = etype == "spring_damper"
            vals = {}
            for f, kind in fields.items():
                default = None if f == "stiffness" else ([0.0, 0.0, 0.0] if vec else 0.0)
                v = self.field(item, tmpl, ename, tname, key, f, kind, default, vector=vec)
                vals[f] = v if isinstance(v, tuple) else (v,)
            at = self.field(item, None, ename, None, key, "at", "length") if vec else ("", "", "")
            clearance = ()
            if "clearance" in item:
                if not vec:
                    self.fail(f"{key}.clearance", "only a spring_damper has a clearance")
                clearance = self.field(item, None, ename, None, key, "clearance", "length", vector=True)
            preload = item.get("preload", (tmpl or {}).get("preload", "balance" if vec else None))
            if preload is not None and not vec:
                self.fail(f"{key}.preload", "only a spring_damper has a preload")
            balanced = preload == "balance"
            if isinstance(preload, str) and not balanced and not any(ch.isdigit() for ch in preload):
                self.fail(f"{key}.preload", f"expected \"balance\" or a force, got {preload!r}")
            given = "" if balanced or not vec else self.field(item, tmpl, ename, tname, key, "preload", "force", vector=False)
            mirror = item.get("mirror", False)
            if not isinstance(mirror, bool):
                self.fail(f"{key}.mirror", "expected true or false")
            twins = [("L", 1), ("R", -1)] if mirror else [("", 1)]
            for suffix, sign in twins:
                full = ename + suffix
                if full in names:
                    self.fail(key, f"element name '{full}' used twice")
                names.add(full)
                pre = given
                if balanced:
                    pre = self.add_param(f"{full}.preload", "force", 0.0, BALANCE_SOURCE, f"{key}.preload")
                elements.append(ForceElement(full, etype, (pair[0], pair[1]), at, sign, vals["stiffness"], vals["damping"],
                                             clearance, pre, balanced))
        return elements

    def brake_entries(self, section: str, bodies: dict[str, Body], known: set[str], host: str, kind: str,
                      fields: set[str], template_fields: set[str], placement: str | None, placement_hint: str = ""):
        """The checks ``[[brake_shoes]]`` and ``[[disc_brakes]]`` share, entry by entry: an array
        of tables, known keys (``fields`` beside ``wheelset``, the ``host`` body key, ``template``
        and ``placement``; ``template_fields`` and ``placement`` in a template of ``kind``), a wheelset,
        another body as the host, and the placement ``ahead``/``behind`` (default
        ``placement``, None: required).  Yields (key, item, wheelset, template, template name,
        axle index, placement sign: +1 ahead, -1 behind)."""
        raw = self.data.get(section, [])
        if not isinstance(raw, list):
            self.fail(section, f"expected an array of tables [[{section}]]")
        for i, item in enumerate(raw):
            key = f"{section}[{i}]"
            item = self.table(item, key)
            self.check_keys(item, key, {"wheelset", host, "template", "placement", *fields})
            ws = item.get("wheelset")
            if not isinstance(ws, str) or not isinstance(bodies.get(ws), Wheelset):
                self.fail(f"{key}.wheelset", f"'{ws}' is not a wheelset of this vehicle")
            on = item.get(host)
            # a disc brake may name one caliper body per disc (a list, checked against lateral)
            for one in (on if isinstance(on, list) and on and host == "caliper_on" else [on]):
                if not isinstance(one, str) or one not in known or one == ws:
                    self.fail(f"{key}.{host}", f"'{one}' is not another body of this vehicle")
            tmpl, tname = self.template_of(item, key, kind)
            if tmpl is not None:
                self.check_keys(tmpl, f"templates.{tname}", {"kind", "placement", *template_fields})
            where = item.get("placement", (tmpl or {}).get("placement", placement))
            if not isinstance(where, str) or where not in ("ahead", "behind"):
                self.fail(f"{key}.placement", "expected 'ahead' or 'behind'" + placement_hint)
            index = "".join(ch for ch in ws if ch.isdigit()) or ws
            yield key, item, ws, tmpl, tname, index, 1 if where == "ahead" else -1

    def read_shoes(self, bodies: dict[str, Body], known: set[str]) -> list[BrakeShoe]:
        shoes: list[BrakeShoe] = []
        entries = self.brake_entries("brake_shoes", bodies, known, "unit_on", "brake_shoe", {"failed", *_SHOE_FIELDS},
                                     set(_SHOE_FIELDS), "ahead")
        for key, item, ws, tmpl, tname, index, placement in entries:
            failed = item.get("failed", [False, False])
            if not (isinstance(failed, list) and len(failed) == 2 and all(isinstance(f, bool) for f in failed)):
                self.fail(f"{key}.failed", "expected [left, right] as two booleans")
            law = item.get("friction", (tmpl or {}).get("friction"))
            law = law if isinstance(law, str) and not law.strip()[:1].isdigit() else ""
            if law and law != "composite_high":
                self.fail(f"{key}.friction", f"unknown shoe friction law {law!r} (have: composite_high, or a number)")
            for (suffix, side), is_failed in zip((("L", 1), ("R", -1)), failed):
                sname = f"shoe{index}{suffix}"
                vals = {f: self.field(item, tmpl, sname, tname, key, f, k, 0.0 if f == "friction" else None)
                        for f, k in _SHOE_FIELDS.items() if not (law and f == "friction")}
                vals.setdefault("friction", "")
                vals["friction_law"] = law
                failed_name = self.add_param(f"{sname}.failed", "dimensionless", float(is_failed), "spec")
                shoes.append(BrakeShoe(sname, ws, item["unit_on"], side, placement, failed=failed_name, **vals))
        return shoes

    def read_discs(self, bodies: dict[str, Body], known: set[str]) -> list[DiscBrake]:
        """``[[disc_brakes]]``: one entry per wheelset, one disc per value of ``lateral``, named
        ``disc<axle>_<k>`` (k = 1, 2, ... in the order of ``lateral``); ``caliper_on`` one body for
        all of them, or a list of one body per disc (separate caliper bodies)."""
        discs: list[DiscBrake] = []
        disc_fields = {"lateral", *_DISC_FIELDS}
        entries = self.brake_entries("disc_brakes", bodies, known, "caliper_on", "disc_brake", disc_fields, disc_fields,
                                     None, " (pads ahead of or behind the axle)")
        for key, item, ws, tmpl, tname, index, placement in entries:
            owner = f"disc{index}"
            if any(d.wheelset == ws for d in discs):
                self.fail(f"{key}.wheelset", f"'{ws}' has a [[disc_brakes]] entry already (one entry per wheelset)")
            lateral = item.get("lateral", (tmpl or {}).get("lateral"))
            values = lateral.get("value") if isinstance(lateral, dict) else lateral
            if not (isinstance(values, list) and values):
                where = f"{key}.lateral" if "lateral" in item or tmpl is None else f"templates.{tname}.lateral"
                self.fail(where, "expected a list of the discs' lateral positions (one value per disc)")
            lats = self.field(item, tmpl, owner, tname, key, "lateral", "length", vector=True,
                              axes=tuple(str(k) for k in range(1, len(values) + 1)))
            vals = {f: self.field(item, tmpl, owner, tname, key, f, kind) for f, kind in _DISC_FIELDS.items()}
            calipers = item["caliper_on"]
            if isinstance(calipers, list) and len(calipers) != len(lats):
                self.fail(f"{key}.caliper_on", f"{len(calipers)} caliper bodies for {len(lats)} discs "
                                               "(one body, or one per value of lateral)")
            for k, lat in enumerate(lats, start=1):
                on = calipers[k - 1] if isinstance(calipers, list) else calipers
                discs.append(DiscBrake(f"{owner}_{k}", ws, on, placement, lat, **vals))
        return discs

    def read_drives(self, bodies: dict[str, Body]) -> list[Drive]:
        drives: list[Drive] = []
        raw = self.data.get("drives", [])
        if not isinstance(raw, list):
            self.fail("drives", "expected an array of tables [[drives]]")
        for i, item in enumerate(raw):
            key = f"drives[{i}]"
            item = self.table(item, key)
            self.check_keys(item, key, {"name", "wheelset", "reaction_on", "torque", "template"})
            ws = item.get("wheelset")
            if ws is None:
                self.fail(f"{key}.wheelset", "missing value")
            if not (isinstance(ws, str) and isinstance(bodies.get(ws), Wheelset)):
                self.fail(f"{key}.wheelset", f"{ws!r} is not a wheelset of this vehicle")
            index = "".join(ch for ch in ws if ch.isdigit()) or ws
            dname = item.get("name", f"drive{index}")
            if not isinstance(dname, str) or not dname or "." in dname or "*" in dname:
                self.fail(f"{key}.name", "expected a name without '.' or '*'")
            if dname in {d.name for d in drives}:
                self.fail(f"{key}.name", f"drive name '{dname}' used twice (give each drive its own 'name')")
            key = f"drives.{dname}"
            reaction = item.get("reaction_on")
            if reaction is None:
                self.fail(f"{key}.reaction_on", "missing value (the bogie frame or motor body carrying the motor)")
            if not (isinstance(reaction, str) and reaction in bodies):
                self.fail(f"{key}.reaction_on", f"unknown body {reaction!r}")
            if isinstance(bodies[reaction], Wheelset):
                self.fail(f"{key}.reaction_on", f"'{reaction}' is a wheelset; the motor's reaction acts on a bogie "
                                                "frame or a motor body")
            tmpl, tname = self.template_of(item, key, "drive")
            if tmpl is not None:
                self.check_keys(tmpl, f"templates.{tname}", {"kind", "torque"})
            torque = self.field(item, tmpl, dname, tname, key, "torque", "moment")
            drives.append(Drive(dname, ws, reaction, torque))
        return drives

    def read_variants(self, bodies: dict[str, Body]) -> dict[str, Variant]:
        raw = self.table(self.data.get("variants", None) or self.fail("variants", "missing [variants] table"), "variants")
        variants = {}
        for vname, item in raw.items():
            key = f"variants.{vname}"
            item = self.table(item, key)
            self.check_keys(item, key, {"description", "coordinates", "gravitational_stiffness", "omit", "speed", "track",
                                        "contact", "flexible_track"})
            coords_raw = self.table(item.get("coordinates") or self.fail(f"{key}.coordinates", "missing value"),
                                    f"{key}.coordinates")
            override = {}
            if "contact" in item:  # only the choices given replace the wheelsets' own
                given = self.table(item["contact"], f"{key}.contact")
                parsed = self.read_contact({"contact": given}, None, None, key)
                override = {k: v for k, v in parsed.items() if k in given or k.endswith("_sha256")}
                for w in (b for b in bodies.values() if isinstance(b, Wheelset)):
                    merged = {**w.contact, **override}
                    needed = {f for choice, value in merged.items() for f in _CONTACT_NEEDS.get((choice, value), ())}
                    missing = sorted(f for f in needed if not getattr(w, f))
                    if missing:
                        self.fail(f"{key}.contact", f"wheelset '{w.name}' has no {missing[0]} (needed by these choices)")
            coords: dict[str, tuple[str, ...]] = {}
            spin: list[str] = []
            for pattern, names in coords_raw.items():
                matched = [b for b in bodies if fnmatch.fnmatchcase(b, pattern)]
                if not matched:
                    self.fail(f"{key}.coordinates.{pattern}", "matches no body")
                if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
                    self.fail(f"{key}.coordinates.{pattern}", "expected a list of coordinate names")
                for b in matched:
                    allowed = ("pitch",) if getattr(bodies[b], "hung_on", "") else COORDINATES
                    if isinstance(bodies[b], Wheelset):
                        rigid = {**bodies[b].contact, **override}["normal"] == "rigid"
                        allowed = (("x", "y", "yaw") if rigid else WHEELSET_COORDINATES) + ("spin",)
                    if getattr(bodies[b], "flexible", None):
                        allowed = allowed + ("modes",)
                    for n in names:
                        if n not in allowed:
                            hint = " (z and roll need contact.normal = 'elastic')" if n in ("z", "roll") else ""
                            self.fail(f"{key}.coordinates.{pattern}",
                                      f"'{n}' is not a coordinate of {b} (allowed: {', '.join(allowed)}){hint}")
                    coords[b] = tuple(c for c in COORDINATES if c in names) + (("modes",) if "modes" in names else ())
                    if "spin" in names and b not in spin:
                        spin.append(b)
            if not any(coords.values()):
                self.fail(f"{key}.coordinates", "no active coordinate")
            grav = item.get("gravitational_stiffness", False)
            if not isinstance(grav, bool):
                self.fail(f"{key}.gravitational_stiffness", "expected true or false")
            omit_raw = item.get("omit", [])
            if not (isinstance(omit_raw, list) and all(isinstance(o, str) for o in omit_raw)):
                self.fail(f"{key}.omit", "expected a list of body names or patterns")
            omit = tuple(b for b in bodies if any(fnmatch.fnmatchcase(b, o) for o in omit_raw))
            for o in omit_raw:
                if not any(fnmatch.fnmatchcase(b, o) for b in bodies):
                    self.fail(f"{key}.omit", f"'{o}' matches no body")
            clash = [b for b in omit if coords.get(b)]
            if clash:
                self.fail(f"{key}.omit", f"'{clash[0]}' is omitted but has active coordinates")
            speed = item.get("speed", "parameter")
            if speed not in ("parameter", "state", "prescribed"):
                self.fail(f"{key}.speed", f"expected \"parameter\", \"state\" or \"prescribed\", got {speed!r}")
            track = item.get("track", "straight")
            if track not in ("straight", "curved"):
                self.fail(f"{key}.track", f"expected \"straight\" or \"curved\", got {track!r}")
            spin_order = tuple(w for w in bodies if w in spin)  # spec order, like the coordinates
            flex_track = item.get("flexible_track", "")
            if flex_track:
                if not isinstance(flex_track, str):
                    self.fail(f"{key}.flexible_track", "expected the name of a track spec or a .toml file")
                if track != "curved":
                    self.fail(f"{key}.flexible_track", "a flexible track needs track = \"curved\" (the rails' "
                                                       "displacement enters through the rail inputs)")
                rigid = [w for w in bodies.values() if isinstance(w, Wheelset)
                         and {**w.contact, **override}["normal"] != "elastic"]
                if rigid:
                    self.fail(f"{key}.flexible_track", f"wheelset '{rigid[0].name}' has rigid normal contact; the "
                                                       "track's deflection enters the Hertz gap (contact.normal = 'elastic')")
                load_track(flex_track, self.path, f"{key}.flexible_track")  # a bad track spec fails on load
                if flex_track.endswith(".toml"):  # a file: kept by its absolute path
                    flex_track = str((self.path.parent / flex_track).resolve())
            variants[vname] = Variant(vname, str(item.get("description", "")), coords, grav, omit, spin_order, speed,
                                      track, override, flex_track)
        return variants


_TRACK_FIELDS = {
    "rail_mass": ("rail.mass", "linear_density"),
    "rail_bending_stiffness": ("rail.bending_stiffness", "bending_stiffness"),
    "sleeper_spacing": ("sleeper.spacing", "length"),
    "rail_seat_half_distance": ("sleeper.rail_seat", "length"),
    "sleeper_mass": ("sleeper.mass", "mass"),
    "sleeper_roll_inertia": ("sleeper.roll_inertia", "inertia"),
    "ballast_mass": ("ballast.mass", "mass"),
    "fastener_stiffness": ("fastener.stiffness", "stiffness"),
    "fastener_damping": ("fastener.damping", "damping"),
    "ballast_stiffness": ("ballast.stiffness", "stiffness"),
    "ballast_damping": ("ballast.damping", "damping"),
    "ballast_shear_stiffness": ("ballast.shear_stiffness", "stiffness"),
    "ballast_shear_damping": ("ballast.shear_damping", "damping"),
    "subgrade_stiffness": ("subgrade.stiffness", "stiffness"),
    "subgrade_damping": ("subgrade.damping", "damping"),
}
#: the fields of a track with lateral and torsional rail motion (``lateral = true``), besides those
_TRACK_LATERAL_FIELDS = {
    "rail_lateral_bending_stiffness": ("rail.lateral_bending_stiffness", "bending_stiffness"),
    "rail_torsional_stiffness": ("rail.torsional_stiffness", "bending_stiffness"),
    "rail_roll_inertia": ("rail.roll_inertia", "inertia_per_length"),
    "rail_head_height": ("rail.head_height", "length"),
    "fastener_lateral_stiffness": ("fastener.lateral_stiffness", "stiffness"),
    "fastener_lateral_damping": ("fastener.lateral_damping", "damping"),
    "fastener_roll_stiffness": ("fastener.roll_stiffness", "rotational_stiffness"),
    "fastener_roll_damping": ("fastener.roll_damping", "rotational_damping"),
    "ballast_lateral_stiffness": ("ballast.lateral_stiffness", "stiffness"),
    "ballast_lateral_damping": ("ballast.lateral_damping", "damping"),
}
#: track fields that must be positive (the others may be zero: an undamped track)
_TRACK_POSITIVE = {"rail_mass", "rail_bending_stiffness", "sleeper_spacing", "rail_seat_half_distance", "sleeper_mass",
                   "sleeper_roll_inertia", "ballast_mass", "rail_lateral_bending_stiffness", "rail_roll_inertia"}


def load_track(name: str, referrer="", key: str = "flexible_track") -> TrackSpec:
    """A flexible track spec: a built-in name (``modelgen/tracks/NAME.toml``) or a ``.toml`` file
    (relative to ``referrer``'s folder).  Parameters are named ``track.<part>.<quantity>``
    (``track.fastener.stiffness``); ``[track]`` gives ``bays`` (sleeper bays of the ring) and
    ``waves`` (rail waves kept per rail, at most ``bays``), both structural, and optionally
    ``lateral = true`` (lateral and torsional rail motion, lateral sleeper motion: the fields of
    ``_TRACK_LATERAL_FIELDS`` are then required as well, and refused without it)."""
    if name.endswith(".toml"):
        path = Path(name) if Path(name).is_absolute() else (Path(referrer).parent / name)
        if not path.is_file():
            raise SpecError(referrer, key, f"no such track spec file '{name}'")
    else:
        path = TRACK_DIR / f"{name}.toml"
        if not path.is_file():
            have = ", ".join(sorted(p.stem for p in TRACK_DIR.glob("*.toml")))
            raise SpecError(referrer, key, f"unknown track '{name}' (built-ins: {have}; or give a .toml file)")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(path, "toml", str(exc).split("\n")[0]) from None
    reader = _Reader(path, data)
    reader.check_keys(data, "", {"track", "parameters"})
    head = reader.table(data.get("track") or reader.fail("track", "missing [track] table"), "track")
    reader.check_keys(head, "track", {"name", "title", "bays", "waves", "lateral"})
    lateral = head.get("lateral", False)
    if not isinstance(lateral, bool):
        reader.fail("track.lateral", f"expected true or false, got {lateral!r}")
    ints = {}
    for k, low in (("bays", 4), ("waves", 1)):
        v = head.get(k)
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            reader.fail(f"track.{k}", f"expected a whole number of at least {low}, got {v!r}")
        ints[k] = v
    if ints["waves"] > ints["bays"]:
        reader.fail("track.waves", f"at most bays = {ints['bays']} (shorter waves than a sleeper bay alias on the sleepers)")
    given = reader.table(data.get("parameters") or reader.fail("parameters", "missing [parameters] table"), "parameters")
    fields = _TRACK_FIELDS | (_TRACK_LATERAL_FIELDS if lateral else {})
    for f in given:
        if f in _TRACK_LATERAL_FIELDS and not lateral:
            reader.fail(f"parameters.{f}", "a lateral track's value: set lateral = true in [track] (or leave it out)")
    reader.check_keys(given, "parameters", set(fields))
    for f, (pname, kind) in fields.items():
        if f not in given:
            reader.fail(f"parameters.{f}", "missing value")
        value, source = reader.quantity(given[f], f"parameters.{f}", kind, f)
        if f in _TRACK_POSITIVE and value <= 0:
            reader.fail(f"parameters.{f}", f"must be positive, got {given[f]!r}")
        if value < 0:
            reader.fail(f"parameters.{f}", f"must not be negative, got {given[f]!r}")
        reader.add_param(f"track.{pname}", kind, value, source)
    return TrackSpec(str(head.get("name", path.stem)), str(path), reader.params, ints["bays"], ints["waves"], lateral)
