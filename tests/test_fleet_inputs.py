"""The fleet's inputs (manifest, folders, robot names), the per-robot series (alerts, onsets), bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mplog.errors import InputError
from mplog.fleet.inputs import collect_logs
from mplog.fleet.series import track


def _bag(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"not read here")
    return path


def test_folder_layout_names_the_robot(tmp_path: Path) -> None:
    _bag(tmp_path / "alpha" / "2026-01-05" / "a.mcap")
    _bag(tmp_path / "beta" / "b.db3")
    _bag(tmp_path / "stray.mcap")
    logs = collect_logs([tmp_path], robot_name="gamma")
    assert sorted((log.path.name, log.robot) for log in logs) == [
        ("a.mcap", "alpha"),
        ("b.db3", "beta"),
        ("stray.mcap", "gamma"),
    ]
    with pytest.raises(InputError, match="--robot-name"):
        collect_logs([tmp_path])


def _named_bag(path: Path, robot: str | None) -> Path:
    """A tiny real bag whose metadata names ``robot`` (nothing for None)."""
    from mplog.io.bag_writer import BagWriter

    with BagWriter(path, custom_data={"robot_name": robot} if robot else None) as bag:
        bag.add_topic("/cmd_vel", "geometry_msgs/msg/Twist")
        bag.write("/cmd_vel", 1_000_000_000, bag.messages.twist(0.5, 0.0))
    return path


@pytest.mark.parametrize("suffix", [".mcap", ".db3"])
def test_a_rosbag2_bag_names_its_robot_in_its_metadata(tmp_path: Path, suffix: str) -> None:
    from mplog.io.bag_metadata import robot_name

    named = _named_bag(tmp_path / f"named{suffix}", "delta")
    plain = _named_bag(tmp_path / f"plain{suffix}", None)
    assert robot_name(named) == "delta" and robot_name(plain) is None
    logs = collect_logs([named, plain], robot_name="gamma")  # the bag's own name first, --robot-name for the rest
    assert [(log.path.name, log.robot) for log in logs] == [(named.name, "delta"), (plain.name, "gamma")]
    with pytest.raises(InputError, match="--custom-data robot_name=NAME"):
        collect_logs([plain])


def test_a_folder_layout_outranks_the_bag_s_metadata_and_damage_is_no_name(tmp_path: Path) -> None:
    from mplog.io.bag_metadata import robot_name

    _named_bag(tmp_path / "alpha" / "a.mcap", "delta")
    (log,) = collect_logs([tmp_path])
    assert log.robot == "alpha"
    ros1 = _named_bag(tmp_path / "x.bag", None)
    assert robot_name(ros1) is None
    torn = tmp_path / "torn.mcap"
    torn.write_bytes((tmp_path / "alpha" / "a.mcap").read_bytes()[:40])
    assert robot_name(torn) is None


def test_manifest_rows_dates_and_errors(tmp_path: Path) -> None:
    _bag(tmp_path / "logs" / "a.mcap")
    manifest = tmp_path / "manifest.csv"
    manifest.write_text("path,robot,recorded_at\nlogs/a.mcap,r1,2026-03-01T08:00:00Z\n")
    (log,) = collect_logs([manifest])
    assert (log.robot, log.recorded_at.isoformat()) == ("r1", "2026-03-01T08:00:00+00:00")
    manifest.write_text("path,robot,recorded_at\nlogs/missing.mcap,r1,2026-03-01\n")
    with pytest.raises(InputError, match="row 2: no such log"):
        collect_logs([manifest])
    manifest.write_text("path,robot,recorded_at\nlogs/a.mcap,r1,yesterday\n")
    with pytest.raises(InputError, match="not an ISO 8601"):
        collect_logs([manifest])
    manifest.write_text("path,robot,recorded_at\nlogs/a.mcap,r1,\nlogs/a.mcap,r2,\n")
    with pytest.raises(InputError, match="claimed by two robots"):
        collect_logs([manifest])


def test_empty_fleet(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="the fleet is empty"):
        collect_logs([tmp_path])


def test_cli_bad_input_is_one_line(tmp_path: Path, mplog) -> None:
    code, _, err = mplog("fleet", "extract", tmp_path, "--output", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1 and "the fleet is empty" in err
    code, _, err = mplog("fleet", "report", tmp_path)
    assert code == 2 and "not a fleet folder" in err


def test_series_finds_a_step_and_a_ramp_and_leaves_noise_alone() -> None:
    rng = np.random.default_rng(3)
    days = np.arange(10.0)
    noise = 0.004 * rng.standard_normal(10)
    std = np.full(10, 0.004)
    step = track("cap", days, 6.6 * (1 + noise - 0.3 * (days >= 6)), 6.6 * std, 0.10, 2)
    assert step.alert_index == 6 and step.onset is not None and step.onset.model == "step" and step.onset.day == 6
    ramp = track("ratio", days, 1 + noise - 0.01 * np.maximum(days - 3, 0), std, 0.02, 2)
    assert ramp.onset is not None and ramp.onset.model == "ramp" and abs(ramp.onset.day - 3) < 1.0
    assert ramp.alert_index is not None and 5 <= ramp.alert_index <= 6
    assert abs(ramp.onset.size + 0.01) < 0.002
    healthy = track("gain", days, 1 + noise, std, 0.03, 2)
    assert healthy.alert_index is None and healthy.onset is None
    one_bad_log = track("gain", days, 1 + noise + 0.1 * (days == 4), std, 0.03, 2)
    assert one_bad_log.alert_index is None
