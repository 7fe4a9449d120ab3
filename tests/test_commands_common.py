"""What every command shares (drake_brake/commands/common.py): output paths checked before a
run, one-line argument errors, Ctrl-C in one line, and the lock on --out."""

import signal
from pathlib import Path

import pytest

from drake_brake.commands import common
from drake_brake.commands.common import ArgumentError, Parser, check_writable, output_lock

LONG = "x" * 300


def _folder_with_traps(tmp_path):
    (tmp_path / "loop").symlink_to("loop")
    (tmp_path / "file").write_text("")
    (tmp_path / "dangling").symlink_to("nowhere")
    return tmp_path


@pytest.mark.parametrize(
    "name, folder, message",
    [
        ("loop", True, r"--x: '.*loop' is a symlink loop; give a folder path$"),
        ("loop", False, r"--x: '.*loop' is a symlink loop; give a file path$"),
        ("loop/below", True, r"--x: '.*loop/below' is a symlink loop; give a folder path$"),
        (
            LONG,
            True,
            r"--x: '.*/x{20}…\(300 characters\)' is a name too long for the file system \(its "
            r"longest name has 300 bytes; at most 255 per name\); give a folder path$",
        ),
        (
            f"new/{LONG}/deeper",
            False,
            r"--x: the name 'x{20}…\(300 characters\)' is too long for the file system "
            r"\(at most 255 bytes per name\)$",
        ),
        ("file", True, r"--x: '.*file' exists and is not a folder$"),
        ("file/below", True, r"--x: cannot make '.*file/below': '.*file' is a file, not a folder"),
        ("dangling", True, r"--x: '.*dangling' is a broken link \(to 'nowhere'\); give a folder"),
        (".", False, r"--x: '.*' is a folder; give a file path$"),
    ],
)
def test_a_bad_output_path_is_named_and_nothing_is_made(tmp_path, name, folder, message):
    root = _folder_with_traps(tmp_path)
    before = sorted(p.name for p in root.iterdir())
    with pytest.raises(ArgumentError, match=message):
        check_writable(root / name, "--x", folder=folder)
    assert sorted(p.name for p in root.iterdir()) == before


def test_a_good_output_path_passes_and_nothing_is_made(tmp_path):
    check_writable(tmp_path / "new" / "deeper", "--out", folder=True)
    check_writable(tmp_path / "new" / "s.json", "--json", folder=False)
    check_writable(tmp_path / "a" / ".." / "b", "--out", folder=True)
    check_writable(tmp_path, "--out", folder=True)  # an existing folder
    (tmp_path / "s.json").write_text("")
    check_writable(tmp_path / "s.json", "--json", folder=False)  # overwritten at the end
    check_writable("/dev/null", "--json", folder=False)  # a device takes what is written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_a_path_that_cannot_be_written_is_refused():
    # Nothing can create files in /proc, not even root (who passes every permission check).
    with pytest.raises(ArgumentError, match=r"--out: cannot write under '/proc'"):
        check_writable("/proc/drake_brake_test/deeper", "--out", folder=True)


def _parser():
    p = Parser(prog="drake-brake test")
    p.add_argument("--sweep-threshold", help="thresholds ε, m")
    p.add_argument("--n", type=int)
    return p


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["--sweep-threshold", "-0.1,0.05"],
            r"^--sweep-threshold: needs a value; '-0\.1,0\.05' reads as an option \(write "
            r"--sweep-threshold=-0\.1,0\.05 for a value that starts with '-'\)$",
        ),
        (["--sweep-threshold"], r"^--sweep-threshold: needs a value \(thresholds ε, m\)$"),
        (["--n", "x"], r"^drake-brake test: argument --n: invalid int value: 'x' \(see "),
        (["--bogus"], r"^drake-brake test: unrecognized arguments: --bogus \(see drake-brake"),
    ],
)
def test_argument_errors_are_one_line_naming_the_flag(argv, message):
    with pytest.raises(ArgumentError, match=message):
        _parser().parse_args(argv)


def test_a_value_starting_with_a_dash_passes_with_an_equals_sign():
    assert _parser().parse_args(["--sweep-threshold=-0.1,0.05"]).sweep_threshold == "-0.1,0.05"


def test_ctrl_c_ends_a_command_in_one_line_with_130(capsys):
    def interrupted(argv):
        raise KeyboardInterrupt

    assert common.guarded(interrupted)([]) == 128 + signal.SIGINT == 130
    assert capsys.readouterr().err == "interrupted (SIGINT): nothing written\n"


def test_a_second_run_into_a_held_folder_is_refused(tmp_path):
    out = tmp_path / "new" / "out"
    with output_lock(out, "--out"):
        assert out.is_dir()
        with pytest.raises(
            ArgumentError,
            match=r"^--out: another run is writing into '.*new/out'; wait for it to end or give "
            r"another --out$",
        ):
            with output_lock(out, "--out"):
                pass
        assert out.is_dir()  # the refused run leaves the holder's folder alone
    assert list(tmp_path.iterdir()) == []  # made for a run that wrote nothing: removed again
    with output_lock(out, "--out"):
        (out / "summary.json").write_text("{}")
    assert (out / "summary.json").is_file()
    with output_lock(out, "--out"):  # free again once the first run is over
        pass


def test_the_lock_leaves_a_folder_it_did_not_make(tmp_path):
    with pytest.raises(RuntimeError):
        with output_lock(tmp_path, "--out"):
            raise RuntimeError
    assert tmp_path.is_dir()


def test_package_path_makes_a_models_package_known(tmp_path, capsys):
    """example-robot-data's UR5 in a folder not named as its package:// URLs say: refused,
    naming the package and the flag; with --package-path NAME=DIR, it runs."""
    import shutil

    from drake_brake import packages
    from drake_brake.commands import cli

    data = Path(__file__).parent / "data" / "example-robot-data"
    shutil.copytree(data, tmp_path / "renamed")
    ur5 = tmp_path / "renamed" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
    argv = ["validate", "--states", "1", "--controller", "simultaneous", "--repeats", "1"]
    argv += ["--predictor", "varying_inertia", "--no-progress", "--robot", str(ur5)]
    try:
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert "refers to package://example-robot-data/..., a package this run does not know" in err
        assert "give --package-path example-robot-data=DIR" in err
        flag = f"--package-path=example-robot-data={tmp_path / 'renamed'}"
        assert cli.main([*argv, flag]) == 0
        assert "simultaneous   varying_inertia      1" in capsys.readouterr().out
        assert cli.main([*argv, "--package-path", str(tmp_path / "nowhere")]) == 2
        assert "--package-path: '" in capsys.readouterr().err
    finally:
        packages.clear_package_paths()
