"""What the commands do with their output folders, as library functions."""

import pytest

from prescribed.output.folders import OutputFolderError, claim_folder, other_output
from prescribed.scenario.laws import options_table
from prescribed.study.compare import remove_stale_folders


def test_a_folder_is_claimed_once_and_its_stale_temporaries_go(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    stale = out / ".metrics.json.k3j9x2ab.tmp"  # an atomic write killed before its rename
    stale.write_text("half")
    with claim_folder(out, "run"):
        assert not stale.exists()
        with pytest.raises(OutputFolderError, match=r"^--out .*out: .*pid"):
            claim_folder(out, "run")
    with claim_folder(out, "run"):  # released: claimed again
        pass


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda p: None, "must name a folder"),
        (lambda p: p.write_text("x"), "is a file, not a folder"),
        (
            lambda p: (p.mkdir(), (p / "leaderboard.md").write_text("x")),
            "holds the output of `prescribed bench` (leaderboard.md)",
        ),
    ],
)
def test_a_folder_that_cannot_be_written_is_refused_naming_it(tmp_path, make, words):
    path = tmp_path / "out"
    make(path)
    with pytest.raises(OutputFolderError) as info:
        claim_folder("" if "must name" in words else path, "run")
    assert words in str(info.value) and str(info.value).startswith("--out")


def test_another_commands_output_is_written_over_only_when_asked(tmp_path):
    (tmp_path / "summary.md").write_text("x")
    assert other_output(tmp_path, "run") == ("reproduce", "summary.md")
    assert other_output(tmp_path, "reproduce") is None
    with claim_folder(tmp_path, "run", overwrite=True):
        pass


def test_an_earlier_compares_run_folders_go_and_nothing_else(tmp_path):
    folders = {
        "paper-ppt": ["metrics.json", "trajectory.csv"],
        "px4-250Hz": ["result.npz"],
        "backstepping": ["metrics.json", "notes.txt"],
        "my-notes": ["metrics.json"],
        "smc": [],
    }
    for name, files in folders.items():
        (tmp_path / name).mkdir()
        for f in files:
            (tmp_path / name / f).write_text("x")
    removed = remove_stale_folders(tmp_path, written={"smc"})
    assert removed == ["paper-ppt", "px4-250Hz"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["backstepping", "my-notes", "smc"]


def test_key_value_options_are_typed_as_toml_except_for_text_fields():
    table = options_table(
        "px4", ["px4_version=1.15", "MC_ROLLRATE_P = 0.2", "MC_YAW_P=3", "gains=[0.3, 0.3]"]
    )
    assert table == {
        "kind": "px4",
        "px4_version": "1.15",
        "MC_ROLLRATE_P": 0.2,
        "MC_YAW_P": 3,
        "gains": [0.3, 0.3],
    }  # build_controller names an unknown key
    assert options_table("paper-ppt", ["ts=abc"])["ts"] == "abc"  # the law's check names it
    with pytest.raises(ValueError, match="'=3': must be KEY=VALUE"):
        options_table("paper-ppt", ["=3"])
    with pytest.raises(ValueError, match="ts is given twice"):
        options_table("paper-ppt", ["ts=1", "ts=2"])
