"""drake_brake.packages: where package://NAME/... points, and the messages if it is nowhere."""

import pytest
from pydrake.multibody.parsing import PackageMap

from drake_brake import packages
from drake_brake.errors import DrakeBrakeError
from drake_brake.packages import (
    MODELS_PACKAGE,
    check_known,
    parse_package_path,
    populate,
    referenced_packages,
    resolve_url,
)


@pytest.fixture(autouse=True)
def no_registered_paths():
    packages.clear_package_paths()
    yield
    packages.clear_package_paths()


def _package(folder, name):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "package.xml").write_text(
        f'<?xml version="1.0"?><package format="2"><name>{name}</name></package>'
    )
    return folder


def test_a_folder_is_named_by_its_package_xml_and_by_itself(tmp_path):
    folder = _package(tmp_path / "share" / "example-robot-data", "example_robot_descriptions")
    assert parse_package_path(str(folder), field="f") == [
        ("example_robot_descriptions", folder),
        ("example-robot-data", folder),
    ]
    plain = tmp_path / "plain"
    plain.mkdir()
    assert parse_package_path(str(plain), field="f") == [("plain", plain)]
    assert parse_package_path(f"mine={plain}", field="f") == [("mine", plain)]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("{tmp}/missing", "f: '{tmp}/missing' is not a folder"),
        ("mine=", "f: 'mine=' names no folder; give DIR or NAME=DIR"),
        ("bad name={tmp}", "f: 'bad name' is not a package name"),
    ],
)
def test_bad_package_paths_are_named(tmp_path, spec, message):
    with pytest.raises(DrakeBrakeError, match=message.format(tmp=tmp_path).replace("(", r"\(")):
        parse_package_path(spec.format(tmp=tmp_path), field="f")


def test_populate_finds_package_xml_and_named_folders_above_the_model(tmp_path):
    root = _package(tmp_path / "example-robot-data", "example_robot_descriptions")
    model = root / "robots" / "arm" / "urdf" / "arm.urdf"
    model.parent.mkdir(parents=True)
    inner = _package(root / "robots" / "arm", "arm_description")
    m = PackageMap.MakeEmpty()
    populate(m, model_file=model, wanted=["example-robot-data"])
    assert m.GetPath("arm_description") == str(inner)
    assert m.GetPath("example_robot_descriptions") == str(root)
    assert m.GetPath("example-robot-data") == str(root)
    assert m.Contains(MODELS_PACKAGE)
    # A folder above is taken under its own name only when the model refers to that name.
    m = PackageMap.MakeEmpty()
    populate(m, model_file=model)
    assert not m.Contains("example-robot-data")


def test_given_and_registered_paths_come_before_those_found(tmp_path):
    found = _package(tmp_path / "found", "pkg")
    model = found / "m.urdf"
    given, flag = tmp_path / "given", tmp_path / "flag"
    given.mkdir()
    flag.mkdir()
    m = PackageMap.MakeEmpty()
    populate(m, model_file=model, package_paths=[f"pkg={given}"])
    assert m.GetPath("pkg") == str(given)
    packages.add_package_paths([f"pkg={flag}"])
    m = PackageMap.MakeEmpty()
    populate(m, model_file=model, package_paths=[f"pkg={given}"])
    assert m.GetPath("pkg") == str(flag)  # the command line's first


def test_referenced_packages_and_the_message_for_an_unknown_one(tmp_path):
    text = '<robot>\n<mesh filename="package://a/x.stl"/>\n\n<mesh filename="package://b/y.obj"/>'
    assert referenced_packages(text) == {"a": 2, "b": 4}
    m = PackageMap.MakeEmpty()
    m.Add("a", str(tmp_path))
    with pytest.raises(DrakeBrakeError) as e:
        check_known(m, referenced_packages(text), file=tmp_path / "r.urdf", field="robot model")
    assert str(e.value).startswith(
        f"robot model: '{tmp_path}/r.urdf' line 4 refers to package://b/..., a package this run "
        "does not know: give --package-path b=DIR (or robot.package_paths: ['b=DIR'] in the "
        "scenario)"
    )


def test_resolve_url(tmp_path):
    assert resolve_url(f"package://{MODELS_PACKAGE}/x.urdf", field="f").name == "x.urdf"
    with pytest.raises(DrakeBrakeError, match="f: unknown package 'nope' in 'package://nope/a'"):
        resolve_url("package://nope/a", field="f")
    assert resolve_url("package://p/a.urdf", field="f", package_paths=[f"p={tmp_path}"]) == (
        tmp_path / "a.urdf"
    )
