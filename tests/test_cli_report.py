"""mplog report end to end on a short synthesized bag: the files, the cache, an extract folder as LOG, user errors."""

import json

import pytest
from mplog_cli import invoke

SHORT = ["--duration", "15", "--azimuth-step", "1"]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("report-bags") / "capped.mcap"
    assert invoke("synth", *SHORT, "--seed", "2", "--fault", "left_speed_cap=5", "--output", str(path)) == 0
    return path


@pytest.mark.slow
def test_report_on_a_bag_then_on_its_extract_folder(bag, tmp_path, mplog):
    out = tmp_path / "rep"
    code, stdout, _ = mplog("report", str(bag), "--output", str(out), "--bootstrap", "20")
    assert code == 0
    assert stdout.startswith(f"{out / 'report.md'}: ") and stdout.count("\n") == 1
    for name in ("report.md", "report.json", "twist.png", "wheels.png", "library.png", "trajectory.png"):
        assert (out / name).is_file(), name
    doc = json.loads((out / "report.json").read_text())
    assert doc["format"] == "mplog.report"
    assert doc["log"]["localization"] == "KISS-ICP lidar odometry"
    assert doc["log"]["has_joint_states"] and doc["truth"]["left_cap"] == 5.0
    assert doc["command"].startswith("mplog report ")
    extracted = out / "extract-log"
    for name in ("commands.csv", "wheel_speeds.csv", "truth.json", "trajectory.tum", "library.json"):
        assert (extracted / name).is_file(), name
    stamp = (extracted / "trajectory.tum").stat().st_mtime_ns

    # Again on the unchanged bag: the extraction is reused.
    assert mplog("report", str(bag), "--output", str(out), "--bootstrap", "20")[0] == 0
    assert (extracted / "trajectory.tum").stat().st_mtime_ns == stamp

    # The extract folder itself as LOG, and as its own reference: no change against itself.
    other = tmp_path / "rep2"
    code, stdout, _ = mplog(
        "report",
        str(extracted),
        "--reference",
        str(extracted),
        "-o",
        str(other),
        "--no-truth",
        "--bootstrap",
        "20",
    )
    assert code == 0
    doc = json.loads((other / "report.json").read_text())
    assert doc["truth"] is None
    assert doc["estimates"] == doc["reference_estimates"]
    assert all(f["kind"] == "speed_cap" for f in doc["verdict"]["findings"]), (
        "a log against itself changes nothing else"
    )


@pytest.mark.slow
def test_report_on_what_mplog_extract_wrote_without_the_bag(bag, tmp_path, mplog):
    """An extract folder holds the commands, the joint states and the truth: the report needs no bag."""
    import shutil

    moved = tmp_path / "gone.mcap"
    shutil.copyfile(bag, moved)
    folder = tmp_path / "extracted"
    assert mplog("extract", str(moved), "--output", str(folder))[0] == 0
    assert {"commands.csv", "wheel_speeds.csv", "truth.json"} <= {p.name for p in folder.iterdir()}
    moved.unlink()
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    out = tmp_path / "rep"
    assert mplog("report", str(folder), "-o", str(out), "--bootstrap", "20")[0] == 0
    doc = json.loads((out / "report.json").read_text())
    assert doc["log"]["has_joint_states"] and doc["truth"]["left_cap"] == 5.0
    assert doc["libraries"]["log"]["primitives"] > 0, "the folder's library.json"
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before, "the input folder is not written to"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.mcap"], "no such bag or folder"),
        (["."], "neither an extract output folder"),
    ],
)
def test_user_errors_are_one_line(args, message, tmp_path, mplog, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, stderr = mplog("report", *args, "--output", str(tmp_path / "out"))
    assert code == 2
    assert message in stderr and stderr.count("\n") == 1


def test_an_output_that_is_a_file_is_refused(bag, tmp_path, mplog):
    target = tmp_path / "file.txt"
    target.write_text("keep me")
    code, _, stderr = mplog("report", str(bag), "--output", str(target))
    assert code == 2 and "is a file" in stderr
    assert target.read_text() == "keep me"


def test_a_real_husky_bag_with_only_its_odometry_is_not_judged(realdata, tmp_path, mplog):
    """A real ROS 1 bag with no commands and no lidar, its wheel odometry's twist named as the commands: the twist
    explains the motion because it is the motion, so the report judges nothing, and says what the motion shows."""
    odom = "/husky_velocity_controller/odom"
    bag = realdata / "husky_odom" / "test1.bag"
    out = tmp_path / "husky"
    code, stdout, _ = mplog(
        "report", str(bag), "--cmd-topic", odom, "--pose-topic", odom, "--robot", "husky", "-o", str(out)
    )
    assert code == 0 and "Not judged" in stdout
    doc = json.loads((out / "report.json").read_text())
    assert doc["verdict"]["status"] == "not judged" and doc["verdict"]["degraded"] is False
    assert "estimates" not in doc and doc["log"]["commands"] == "measured twist"
    assert doc["log"]["path_length"] == pytest.approx(359, abs=2)
    assert doc["limits"]["linear"]["reached"] == pytest.approx(1.0, abs=0.05), "a Husky's top speed, 1.0 m/s"
    assert doc["limits"]["linear"]["commanded"] is None and doc["robot"] == {"name": "husky", "assumed": None}
    assert doc["log"]["localization"] == "the bag's pose topic"
