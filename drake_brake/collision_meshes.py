"""A URDF's collision meshes in a form Drake 1.51 measures: its convex hull, as an .obj.

Drake measures a collision mesh as its convex hull, and computes that hull only from .obj, .vtk
and .gltf files ("MakeConvexHull only applies to .obj ..."); many published URDFs give .stl or
.dae. Such a mesh is read (trimesh), its convex hull computed (scipy's Qhull) and written as an
.obj into the cache folder, and the model is parsed from its text with the mesh's filename
pointing at that .obj: Drake then measures the same hull it would have computed itself. A
visual mesh whose file is missing is left out, with a warning (it only draws). Every other
relative mesh filename in them becomes an absolute file:// URL, since the text is no longer
parsed from its folder. Line numbers are kept: Drake's messages still point into the file.
"""

from __future__ import annotations

import hashlib
import io
import os
import re
import tempfile
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import PackageMap

from drake_brake.errors import DrakeBrakeError
from drake_brake.warnings import RunWarning, announce

HULL_SUFFIXES = (".obj", ".vtk", ".gltf")  # the meshes Drake 1.51 computes a convex hull of
CACHE_ENV = "DRAKE_BRAKE_CACHE"  # overrides the cache folder ($XDG_CACHE_HOME/drake_brake)

_COMMENT = re.compile(r"<!--.*?-->", re.S)
_BLOCK = re.compile(r"<(collision|visual)\b[^>]*?(?<!/)>.*?</\1\s*>", re.S)
_FILENAME = re.compile(r"(\bfilename\s*=\s*)([\"'])(.*?)\2", re.S)
_LINK = re.compile(r"<link\b[^>]*?\bname\s*=\s*[\"']([^\"']*)[\"']")


def cache_dir() -> Path:
    """The folder the convex hulls are written into."""
    given = os.environ.get(CACHE_ENV)
    if given:
        return Path(given).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "drake_brake"


def _blank(text: str) -> str:
    """`text` with every character but its newlines removed (keeps the line numbers)."""
    return "\n" * text.count("\n")


def _resolve(name: str, *, folder: Path, package_map: PackageMap) -> Path:
    if name.startswith("package://"):  # its package is known (packages.check_known)
        package, _, rest = name[len("package://") :].partition("/")
        return Path(package_map.GetPath(package)) / rest
    if name.startswith("file://"):
        return Path(name[len("file://") :])
    return (folder / name).absolute()


def convex_hull_obj(mesh_file: Path, *, where: str) -> Path:
    """The convex hull of `mesh_file`'s vertices, as an .obj in the cache folder (written once
    per file content); raises DrakeBrakeError naming `where` and what to change."""
    import trimesh  # only when a model needs it: trimesh imports slowly
    from scipy.spatial import ConvexHull, QhullError

    fix = (
        f"convert '{mesh_file.name}' to .obj (Drake measures .obj, .vtk and .gltf) and point "
        "the <collision> mesh's filename at it"
    )
    try:
        data = mesh_file.read_bytes()
    except OSError as e:
        raise DrakeBrakeError(f"{where}: cannot read '{mesh_file}' ({e.strerror})") from e
    suffix = mesh_file.suffix.lower()
    out = cache_dir() / "hulls" / f"{hashlib.sha256(data).hexdigest()[:24]}{suffix}.obj"
    if out.is_file():
        return out
    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh")
        vertices = np.asarray(mesh.vertices, dtype=float)
    except ImportError as e:  # a .dae needs pycollada
        raise DrakeBrakeError(
            f"{where}: reading '{mesh_file.name}' needs {e.name or 'a package'} (pip install "
            f"{'pycollada' if suffix == '.dae' else e.name}); or {fix}"
        ) from e
    except Exception as e:  # noqa: BLE001 — trimesh raises many kinds for a file it cannot read
        raise DrakeBrakeError(f"{where}: cannot read '{mesh_file}' as a mesh ({e}); {fix}") from e
    if len(vertices) < 4 or not np.isfinite(vertices).all():
        raise DrakeBrakeError(f"{where}: '{mesh_file}' has no solid to measure; {fix}")
    try:
        hull = ConvexHull(vertices)
    except QhullError as e:
        raise DrakeBrakeError(f"{where}: '{mesh_file}' is flat (no convex hull); {fix}") from e
    lines = [f"# convex hull of {mesh_file.name} (drake_brake)"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in hull.points[hull.vertices]]
    index = {int(v): k + 1 for k, v in enumerate(hull.vertices)}
    lines += ["f " + " ".join(str(index[int(v)]) for v in face) for face in hull.simplices]
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, out)  # another process writing the same hull writes the same bytes
    return out


def prepare_urdf(file: Path, text: str, package_map: PackageMap) -> str | None:
    """The URDF text to parse instead of `file` (the module's docstring), or None if `file`
    parses as it is (no collision mesh to convert, no visual mesh missing)."""
    text = _COMMENT.sub(lambda m: _blank(m.group(0)), text)
    folder = file.parent
    changed = False
    missing: list[str] = []

    def where(at: int) -> str:
        links = _LINK.findall(text, 0, at)
        link = f"link '{links[-1]}' of " if links else ""
        return f"robot model: {link}'{file}' line {text.count(chr(10), 0, at) + 1}"

    def block(m: re.Match) -> str:
        nonlocal changed
        kind, body = m.group(1), m.group(0)
        out = []
        last = 0
        for f in _FILENAME.finditer(body):
            name = f.group(3).strip()
            at = m.start() + f.start()
            path = _resolve(name, folder=folder, package_map=package_map)
            if not path.is_file():
                if kind == "visual":
                    missing.append(name)
                    changed = True
                    return _blank(body)
                raise DrakeBrakeError(f"{where(at)}: collision mesh '{name}' does not exist")
            if kind == "collision" and path.suffix.lower() not in HULL_SUFFIXES:
                path = convex_hull_obj(path, where=f"{where(at)}: collision mesh")
                changed = True
            out += [body[last : f.start()], f"{f.group(1)}{f.group(2)}file://{path}{f.group(2)}"]
            last = f.end()
        return "".join(out) + body[last:]

    prepared = _BLOCK.sub(block, text)
    if missing:
        announce(
            [
                RunWarning(
                    "visual_mesh_missing",
                    f"'{file}': {len(missing)} visual mesh(es) missing, left out of the drawing "
                    f"(first: '{missing[0]}'); collision geometry is complete",
                )
            ]
        )
    return prepared if changed else None
