"""The command line: dispatch, and unwritable output paths refused before any run."""

import pytest

from drake_brake.commands import cli, common
from drake_brake.errors import DrakeBrakeError

# Nothing can create files in /proc, not even root (who passes every permission check).
UNWRITABLE = "/proc/drake_brake_test"


def test_help_lists_the_commands(capsys):
    assert cli.main(["--help"]) == 0
    text = capsys.readouterr().out
    assert all(name in text for name in cli.COMMANDS)


def test_unknown_command_exits_2(capsys):
    assert cli.main(["simualte"]) == 2
    assert "unknown command 'simualte'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["simulate", "--json", f"{UNWRITABLE}.json"], "--json"),
        (["simulate", "--out", UNWRITABLE], "--out"),
        (["validate", "--states", "1", "--json", f"{UNWRITABLE}.json"], "--json"),
        (["validate", "--states", "1", "--plots", UNWRITABLE], "--plots"),
        (["figures", "--out", UNWRITABLE], "--out"),
    ],
)
def test_unwritable_output_exits_2_naming_the_flag(argv, flag, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # any default output would land here
    assert cli.main(argv) == 2
    assert f"error: {flag}: cannot write under '/proc'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_check_writable(tmp_path):
    common.check_writable(tmp_path / "new" / "deeper", "--out", folder=True)  # creatable
    common.check_writable(tmp_path / "x.json", "--json", folder=False)
    (tmp_path / "file").write_text("")
    with pytest.raises(DrakeBrakeError, match="--out: .* exists and is not a folder"):
        common.check_writable(tmp_path / "file", "--out", folder=True)
    with pytest.raises(DrakeBrakeError, match="--json: .* is a folder"):
        common.check_writable(tmp_path, "--json", folder=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # nothing created
