"""drake_brake.collision_meshes: a URDF's .stl/.dae collision meshes measured as their convex
hulls, missing visual meshes left out, and the messages that say what to change."""

import importlib.util
import itertools
import logging

import numpy as np
import pytest
import trimesh
from pydrake.geometry import Role, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import PackageMap
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_brake.collision_meshes import convex_hull_obj, prepare_urdf
from drake_brake.errors import DrakeBrakeError

CORNERS = np.array(list(itertools.product([-0.1, 0.1], [-0.2, 0.2], [-0.05, 0.05])))


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DRAKE_BRAKE_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _box_stl(path, extra=()):
    """A binary STL of the box with CORNERS, plus faces through points inside it."""
    box = trimesh.creation.box(extents=[0.2, 0.4, 0.1])
    points = np.vstack([box.vertices, *extra]) if len(extra) else box.vertices
    faces = box.faces.tolist() + [[8 + i, 0, 1] for i in range(len(extra))]
    path.write_bytes(trimesh.Trimesh(points, faces, process=False).export(file_type="stl"))
    return path


def test_an_stl_becomes_the_obj_of_its_convex_hull_written_once(tmp_path, cache):
    stl = _box_stl(tmp_path / "box.stl", extra=[[0.0, 0.0, 0.0], [0.05, 0.1, 0.0]])
    obj = convex_hull_obj(stl, where="w")
    assert obj.parent == cache / "hulls" and obj.suffix == ".obj"
    hull = np.array([line.split()[1:] for line in obj.read_text().splitlines() if line[:2] == "v "])
    hull = hull.astype(float)
    assert len(hull) == 8  # the inner points are gone
    np.testing.assert_allclose(np.sort(hull, axis=0), np.sort(CORNERS, axis=0), atol=1e-7)
    written = obj.stat().st_mtime_ns
    assert convex_hull_obj(stl, where="w") == obj and obj.stat().st_mtime_ns == written


@pytest.mark.parametrize(
    ("content", "name", "message"),
    [
        (b"solid x\nendsolid x\n", "empty.stl", "has no solid to measure"),
        (b"\x00" * 10, "junk.stl", "has no solid to measure"),
    ],
)
def test_meshes_it_cannot_measure_are_named_with_the_fix(tmp_path, content, name, message):
    (tmp_path / name).write_bytes(content)
    with pytest.raises(DrakeBrakeError) as e:
        convex_hull_obj(tmp_path / name, where="robot model: link 'l'")
    assert str(e.value).startswith("robot model: link 'l'")
    assert message in str(e.value)
    assert f"convert '{name}' to .obj" in str(e.value)


def test_a_flat_mesh_has_no_hull(tmp_path):
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 1, 2], [1, 3, 2]])
    (tmp_path / "flat.stl").write_bytes(flat.export(file_type="stl"))
    with pytest.raises(DrakeBrakeError, match="'.*flat.stl' is flat \\(no convex hull\\)"):
        convex_hull_obj(tmp_path / "flat.stl", where="w")


@pytest.mark.skipif(importlib.util.find_spec("collada") is not None, reason="pycollada present")
def test_a_dae_without_pycollada_says_what_to_install(tmp_path):
    (tmp_path / "m.dae").write_text('<?xml version="1.0"?><COLLADA></COLLADA>')
    with pytest.raises(DrakeBrakeError, match=r"needs .*\(pip install pycollada\); or convert"):
        convex_hull_obj(tmp_path / "m.dae", where="w")


URDF = """<?xml version="1.0"?>
<robot name="r">
  <!-- <collision><geometry><mesh filename="gone.stl"/></geometry></collision> -->
  <link name="base">
    <visual><geometry><mesh filename="meshes/missing.dae"/></geometry></visual>
    <visual><geometry><mesh filename="meshes/box.obj"/></geometry></visual>
    <collision>
      <origin xyz="0.5 0 0"/>
      <geometry><mesh filename="meshes/box.stl" scale="2 1 1"/></geometry>
    </collision>
  </link>
</robot>
"""


def _model(tmp_path, text=URDF):
    (tmp_path / "meshes").mkdir(exist_ok=True)
    _box_stl(tmp_path / "meshes" / "box.stl")
    (tmp_path / "meshes" / "box.obj").write_text(
        "".join(f"v {x} {y} {z}\n" for x, y, z in CORNERS) + "f 1 2 3\n"
    )
    model = tmp_path / "r.urdf"
    model.write_text(text)
    return model


def test_the_prepared_urdf_is_measured_as_the_hull_where_the_stl_was(tmp_path, caplog):
    model = _model(tmp_path)
    with caplog.at_level(logging.WARNING, logger="drake_brake.warnings"):
        text = prepare_urdf(model, model.read_text(), PackageMap.MakeEmpty())
    assert "visual_mesh_missing" in caplog.text and "meshes/missing.dae" in caplog.text
    assert text.count("\n") == URDF.count("\n")  # Drake's line numbers still hold
    assert "gone.stl" not in text and "missing.dae" not in text
    assert f'filename="file://{tmp_path}/meshes/box.obj"' in text
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    from pydrake.multibody.parsing import Parser

    Parser(plant).AddModelsFromString(text, "urdf")
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([0.65, 0.0, 0.3]), Sphere(0.05), "probe", _props()
    )
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    (robot,) = [
        g
        for g in inspector.GetAllGeometryIds(Role.kProximity)
        if inspector.GetFrameId(g) != inspector.world_frame_id()
    ]
    shape = inspector.GetShape(robot)
    assert shape.source().path().parent == tmp_path / "cache" / "hulls"
    np.testing.assert_allclose(shape.scale3(), [2, 1, 1])
    (pair,) = query.ComputeSignedDistancePairwiseClosestPoints(1.0)
    # The box, x scaled 2 (±0.2 m about x = 0.5), has its top at z = 0.05 m: the probe above
    # x = 0.65 is 0.2 m from it (unscaled, 0.205 m), to GJK's precision.
    np.testing.assert_allclose(pair.distance, 0.3 - 0.05 - 0.05, atol=1e-5)


def _props():
    from pydrake.geometry import ProximityProperties

    return ProximityProperties()


def test_a_urdf_drake_reads_as_it_is_is_left_alone(tmp_path):
    text = URDF.replace("meshes/box.stl", "meshes/box.obj").replace(
        '<visual><geometry><mesh filename="meshes/missing.dae"/></geometry></visual>', ""
    )
    model = _model(tmp_path, text)
    assert prepare_urdf(model, text, PackageMap.MakeEmpty()) is None


def test_a_missing_collision_mesh_is_named_with_its_link_and_line(tmp_path):
    model = _model(tmp_path, URDF.replace("meshes/box.stl", "meshes/nothing.stl"))
    with pytest.raises(DrakeBrakeError) as e:
        prepare_urdf(model, model.read_text(), PackageMap.MakeEmpty())
    assert str(e.value) == (
        f"robot model: link 'base' of '{model}' line 9: collision mesh 'meshes/nothing.stl' "
        "does not exist"
    )
