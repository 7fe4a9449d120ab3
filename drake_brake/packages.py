"""Where `package://NAME/...` in a robot or scene model points: the package folders a parser
knows (Drake's PackageMap).

A parser knows, in this order: the project's own models (package://drake_brake_models/...);
the folders given on the command line (`--package-path`, kept for the process by
`add_package_paths`) and in the scenario (`robot.package_paths`); every package.xml in the
model's folder or a folder above it (by the name it declares); and a folder above the model
named as a package the model refers to, as ROS installs a package under share/NAME (the
example-robot-data models say package://example-robot-data/... while their package.xml declares
another name). A package named twice keeps the first folder.

A package path is `DIR` (a package's folder: named by its package.xml's <name> if it has one,
and by the folder's own name) or `NAME=DIR`.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path

from pydrake.multibody.parsing import PackageMap

from drake_brake.errors import DrakeBrakeError
from drake_brake.paths import shipped

MODELS_PACKAGE = "drake_brake_models"
MODELS_DIR = shipped("models")
PACKAGE_XML = "package.xml"

_URL = re.compile(r"package://([^/\s\"'<>]+)/")
_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")

# The process's package paths (the command line's), as (name, folder) pairs.
_REGISTERED: list[tuple[str, Path]] = []


def _declared_name(xml: Path) -> str | None:
    """The <name> a package.xml declares (None if it cannot be read or has none)."""
    try:
        name = ET.parse(xml).getroot().findtext("name")
    except (ET.ParseError, OSError):
        return None
    return name.strip() if name and name.strip() else None


def parse_package_path(spec: str, *, field: str) -> list[tuple[str, Path]]:
    """The (name, folder) pairs of one package path `DIR` or `NAME=DIR`; raises DrakeBrakeError
    naming `field` if the folder does not exist or the name is not a package name."""
    name, sep, folder = spec.partition("=")
    if not sep:
        name, folder = "", spec
    if not folder.strip():
        raise DrakeBrakeError(f"{field}: '{spec}' names no folder; give DIR or NAME=DIR")
    directory = Path(folder).expanduser().absolute()
    if not directory.is_dir():
        raise DrakeBrakeError(
            f"{field}: '{folder}' is not a folder (in '{spec}'; give DIR or NAME=DIR)"
        )
    if sep:
        if not _NAME.match(name):
            raise DrakeBrakeError(
                f"{field}: '{name}' is not a package name (letters, digits, '_', '-', '.'), in "
                f"'{spec}'"
            )
        return [(name, directory)]
    names = [directory.name]
    xml = directory / PACKAGE_XML
    declared = _declared_name(xml) if xml.is_file() else None
    if declared is not None and declared != directory.name:
        names.insert(0, declared)
    return [(n, directory) for n in names]


def absolute_spec(spec: str) -> str:
    """A package path with its folder made absolute (for another process or folder)."""
    name, sep, folder = spec.partition("=")
    if not sep:
        return str(Path(spec).expanduser().absolute())
    return f"{name}={Path(folder).expanduser().absolute()}"


def add_package_paths(specs: Iterable[str], *, field: str = "--package-path") -> None:
    """Makes every parser of this process know the packages of `specs` (the command line's)."""
    for spec in specs:
        _REGISTERED.extend(parse_package_path(spec, field=field))


def clear_package_paths() -> None:
    """Forgets the process's package paths (add_package_paths)."""
    _REGISTERED.clear()


def referenced_packages(text: str) -> dict[str, int]:
    """The packages a model's text refers to (package://NAME/...), each with its first line."""
    found: dict[str, int] = {}
    for match in _URL.finditer(text):
        found.setdefault(match.group(1), text.count("\n", 0, match.start()) + 1)
    return found


def _add(package_map: PackageMap, name: str, folder: Path) -> None:
    if not package_map.Contains(name):
        package_map.Add(name, str(folder))


def populate(
    package_map: PackageMap,
    *,
    model_file: Path | None = None,
    package_paths: Sequence[str] = (),
    field: str = "robot.package_paths",
    wanted: Iterable[str] = (),
) -> None:
    """Adds to `package_map` every package this run knows (the module's docstring), those found
    from `model_file` (upwards; `wanted`: the packages it refers to) included."""
    _add(package_map, MODELS_PACKAGE, MODELS_DIR)
    for name, folder in _REGISTERED:
        _add(package_map, name, folder)
    for spec in package_paths:
        for name, folder in parse_package_path(spec, field=field):
            _add(package_map, name, folder)
    if model_file is None:
        return
    wanted = set(wanted)
    for folder in Path(model_file).absolute().parents:
        xml = folder / PACKAGE_XML
        declared = _declared_name(xml) if xml.is_file() else None
        if declared is not None:
            _add(package_map, declared, folder)
        if folder.name in wanted:
            _add(package_map, folder.name, folder)


def check_known(package_map: PackageMap, used: dict[str, int], *, file: Path, field: str) -> None:
    """Raises DrakeBrakeError naming the first package in `used` (name: line in `file`) that
    `package_map` does not know, and how to make it known."""
    for name, line in used.items():
        if not package_map.Contains(name):
            raise DrakeBrakeError(
                f"{field}: '{file}' line {line} refers to package://{name}/..., a package this "
                f"run does not know: give --package-path {name}=DIR (or robot.package_paths: "
                f"['{name}=DIR'] in the scenario), DIR being the folder that package://{name}/ "
                f"stands for; or put a package.xml declaring <name>{name}</name> in that folder, "
                "above the model"
            )


def resolve_url(url: str, *, field: str, package_paths: Sequence[str] = ()) -> Path:
    """The file behind package://NAME/rest, from the packages this run knows."""
    package, _, rest = url[len("package://") :].partition("/")
    package_map = PackageMap.MakeEmpty()
    populate(package_map, package_paths=package_paths, field=field)
    if not package_map.Contains(package):
        raise DrakeBrakeError(
            f"{field}: unknown package '{package}' in '{url}'; allowed: "
            f"package://{MODELS_PACKAGE}/..., a file path, or a package given by --package-path "
            f"{package}=DIR (robot.package_paths in a scenario)"
        )
    return Path(package_map.GetPath(package)) / rest
