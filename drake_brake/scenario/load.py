"""Reading a scenario: Drake's YAML reader parses the text, the parsed tree is checked against
the Scenario dataclasses so that an unknown key or a value of the wrong type is named by its
path (`scene.obstacles[0].centre: unknown key`), and Drake's `yaml_load_typed` builds the
dataclasses (an override text, `--scenario-text`, is merged on top of the file the same way)."""

import dataclasses
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from drake_brake.checks import (
    plain,
)
from drake_brake.errors import DrakeBrakeError
from drake_brake.paths import read_limited, what_is
from drake_brake.scenario.checks import validate_scenario
from drake_brake.scenario.config import DIAGRAMS_DIR, MAX_SCENARIO_BYTES, Scenario

# --- loading -------------------------------------------------------------------------------------


def _field_types(schema) -> dict[str, typing.Any]:
    if dataclasses.is_dataclass(schema):
        return {f.name: f.type for f in dataclasses.fields(schema)}
    return {f.name: f.type for f in schema.__fields__}  # Drake's bound configs (SimulatorConfig)


def _is_number(data, cast) -> bool:
    if isinstance(data, bool):
        return False
    if isinstance(data, int | float):
        return cast is float or isinstance(data, int)
    if isinstance(data, _QuotedStr):  # threshold: "0.1" is a string, not a number
        return False
    try:  # YAML 1.1 (PyYAML, under Drake's reader) reads 1e-3 as a string; Drake converts it
        cast(data)
        return isinstance(data, str)
    except (TypeError, ValueError):
        return False


_LEAVES = {
    float: (lambda x: _is_number(x, float), "a number"),
    int: (lambda x: _is_number(x, int), "an integer"),
    bool: (lambda x: isinstance(x, bool), "true or false"),
    str: (lambda x: isinstance(x, str), "a string"),
}


def _check_tree(where: str, data, schema) -> None:
    """Raises DrakeBrakeError for the first key of the parsed YAML tree `data` that `schema`
    does not have, or the first value of the wrong type, naming its path."""
    if schema in _LEAVES:
        check, what = _LEAVES[schema]
        if not check(data):
            quoted = isinstance(data, _QuotedStr)
            shown, note = (str(data), "; a quoted value is a string") if quoted else (data, "")
            raise DrakeBrakeError(f"{where}: must be {what}, got {plain(shown)!r}{note}")
        return
    origin = typing.get_origin(schema)
    if origin is list:
        (item,) = typing.get_args(schema)
        if not isinstance(data, list):
            raise DrakeBrakeError(f"{where}: must be a list, got {data!r}")
        for i, x in enumerate(data):
            _check_tree(f"{where}[{i}]", x, item)
        return
    if origin is typing.Union:
        _check_union(where, data, schema)
        return
    if not isinstance(data, dict):
        raise DrakeBrakeError(f"{where or 'scenario'}: must be a mapping of keys, got {data!r}")
    if "_tag" in data:
        raise DrakeBrakeError(f"{where or 'scenario'}: takes no type tag ({data['_tag']})")
    fields = _field_types(schema)
    for key, value in data.items():
        path = f"{where}.{key}" if where else str(key)
        if key not in fields:
            raise DrakeBrakeError(f"{path}: unknown key; allowed: {', '.join(fields)}")
        _check_tree(path, value, fields[key])


def _check_union(where: str, data, schema) -> None:
    args = typing.get_args(schema)
    if type(None) in args:  # Optional[T] (an obstacle's motion): absent, or a T
        (inner,) = (t for t in args if t is not type(None))
        if data is not None:
            _check_tree(where, data, inner)
        return
    options = {t.__name__: t for t in args}
    if not isinstance(data, dict):
        raise DrakeBrakeError(f"{where}: must be a mapping of keys, got {data!r}")
    # As in Drake's YAML: an untagged value is of the first type (e.g. !Sphere).
    tag = data.get("_tag", "!" + next(iter(options)))[1:]
    if tag not in options:
        raise DrakeBrakeError(
            f"{where}: unknown type !{tag}; allowed: {', '.join('!' + k for k in options)}"
        )
    _check_tree(where, {k: v for k, v in data.items() if k != "_tag"}, options[tag])


class _QuotedStr(str):
    """A quoted YAML scalar: a string even where it spells a number ("0.1" is not 0.1)."""


class _StrictLoader(yaml.loader.SafeLoader):
    """Drake's YAML loader (pydrake.common.yaml's, as yaml_load_data parses), strict: a key
    given twice is an error (PyYAML lets the last win), and a quoted scalar stays recognisably
    a string for the type checks."""

    def construct_variant(self, tag, node):
        # As Drake's: a tagged mapping (!Sphere {...}) is the mapping plus its "_tag".
        result = self.construct_mapping(node)
        result.update({"_tag": tag})
        return result

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise DrakeBrakeError(
                    f"{key}: duplicate key (line {key_node.start_mark.line + 1}, first on line "
                    f"{seen[key]}); give each key once"
                )
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_str(self, node):
        value = super().construct_yaml_str(node)
        return _QuotedStr(value) if node.style in ("'", '"') else value


_StrictLoader.add_constructor("tag:yaml.org,2002:str", _StrictLoader.construct_yaml_str)
_StrictLoader.add_multi_constructor("", _StrictLoader.construct_variant)


def _parse(text: str, source: str):
    """The YAML tree of `text` (as Drake's yaml_load_data: private root keys dropped)."""
    try:
        tree = yaml.load(text, Loader=_StrictLoader)
    except DrakeBrakeError as e:
        raise DrakeBrakeError(f"{source}: {e}") from None
    except Exception as e:  # noqa: BLE001 — PyYAML's errors have no common base worth naming
        raise DrakeBrakeError(f"{source}: not valid YAML: {e}") from e
    if isinstance(tree, dict):
        tree = {k: v for k, v in tree.items() if not (isinstance(k, str) and k.startswith("_"))}
    return tree


def _load(text: str, source: str, defaults: Scenario | None) -> Scenario:
    tree = _parse(text, source)
    if tree is None and defaults is None:
        raise DrakeBrakeError(
            f"{source}: empty (no keys, only blanks or comments); a scenario needs at least "
            "motion.initial, motion.waypoints and motion.durations"
        )
    tree = {} if tree is None else tree
    try:
        _check_tree("", tree, Scenario)
    except DrakeBrakeError as e:
        raise DrakeBrakeError(f"{source}: {e}") from None
    if not tree:
        return defaults if defaults is not None else Scenario()
    try:
        kwargs = {"defaults": defaults} if defaults is not None else {"schema": Scenario}
        return yaml_load_typed(data=text, **kwargs)
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        raise DrakeBrakeError(f"{source}: {e}") from e


def default_scenario_path() -> Path:
    return DIAGRAMS_DIR / "sphere.yaml"


def resolve_scenario_path(name_or_path: str | Path | None) -> Path:
    """A scenario file: a path, or the name of one in diagrams/ ('plane' -> diagrams/plane.yaml)."""
    if name_or_path is None:
        return default_scenario_path()
    path = Path(name_or_path).expanduser()
    found = what_is(path)
    if found is None:
        return path
    shipped_file = DIAGRAMS_DIR / f"{name_or_path}.yaml"
    if found == "missing" and not path.suffix and "/" not in str(name_or_path):
        if what_is(shipped_file) is None:
            return shipped_file
    if found != "missing":
        raise DrakeBrakeError(f"scenario: '{name_or_path}' is {found}; give a scenario YAML file")
    available = ", ".join(sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml")))
    raise DrakeBrakeError(
        f"scenario: no such file '{name_or_path}'; give a path or one of: {available}"
    )


def load_scenario(
    path: str | Path | None = None, *, override: str = "", text: str | None = None
) -> Scenario:
    """Loads a scenario file (default: the sphere scenario), merges `override` YAML on top and
    validates the result. `text` loads from a string instead of a file."""
    if text is None:
        file = resolve_scenario_path(path)
        source = str(file)
        text = _read_text(file)
    else:
        source = "scenario text"
        _check_text_size(text, source)
    scenario = _load(text, source, None)
    _check_text_size(override, "--scenario-text")
    if override.strip():
        scenario = _load(override, "--scenario-text", scenario)
    return validate_scenario(scenario)


def _read_text(file: Path) -> str:
    """The scenario file's text; a binary or non-UTF-8 file is refused, naming it, and so is
    one above MAX_SCENARIO_BYTES or anything that is not a regular file (a FIFO, a device)."""
    data = read_limited(
        file, limit=MAX_SCENARIO_BYTES, field="scenario", what="a scenario YAML file"
    )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise DrakeBrakeError(
            f"scenario: '{file}' is not a UTF-8 text file (byte 0x{data[e.start]:02x} at offset "
            f"{e.start}); give a scenario YAML file"
        ) from None
    if "\x00" in text:
        raise DrakeBrakeError(
            f"scenario: '{file}' is a binary file (a NUL byte at offset {text.index(chr(0))}); "
            "give a scenario YAML file"
        )
    return text


def _check_text_size(text: str, source: str) -> None:
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_SCENARIO_BYTES:
        raise DrakeBrakeError(
            f"{source}: {size:,} bytes; at most {MAX_SCENARIO_BYTES:,} allowed in a scenario"
        )


def scenario_to_yaml(scenario: Scenario) -> str:
    """The scenario as YAML (what was run, written next to the outputs)."""
    return yaml_dump_typed(scenario)
