"""Every storage a ROS user has: the same log rewritten into each reads back the same messages; damaged
and old files are recovered with a note or refused in one line (real recordings and synthesized bags)."""

from __future__ import annotations

import shutil
import struct

import numpy as np
import pytest

from mplog.bench.bag_variants import VARIANTS, mcap_ros1_profile, ros1_compressed, ros1_unindexed
from mplog.errors import BagError
from mplog.io.bag import open_bag

RECOVERED = {"ros1 no index": "`rosbag reindex`", "mcap no summary": "`mcap recover`"}


def _commands(bag_path):
    with open_bag(bag_path) as bag:
        rows = [(t, m.linear.x, m.angular.z) for _, t, m in bag.messages(["/cmd_vel"])]
        return np.array(rows), bag.message_count, bag.notes


@pytest.fixture(scope="module")
def sources(synth_bags):
    return {"ros1": synth_bags["bag1"], "mcap": synth_bags["mcap"], "sqlite3": synth_bags["db3"]}


@pytest.mark.parametrize("name", list(VARIANTS))
def test_every_variant_reads_the_same_messages(tmp_path, sources, name):
    kind, make, file_name = VARIANTS[name]
    variant = make(sources[kind], tmp_path / file_name)
    expected, expected_count, _ = _commands(sources[kind])
    got, count, notes = _commands(variant)
    assert count == expected_count
    assert np.array_equal(got, expected)
    if name in RECOVERED:
        assert any(f"recovered {count} messages" in n and RECOVERED[name] in n for n in notes), notes
    if name == "sqlite3 empty format":
        assert any("serialization_format empty" in n and "CDR" in n for n in notes), notes


def test_scans_read_alike_from_ros1_profile_mcap(tmp_path, sources):
    from mplog.io.pointcloud import decode_pointcloud2

    variant = mcap_ros1_profile(sources["ros1"], tmp_path / "p.mcap")
    with open_bag(sources["ros1"]) as a, open_bag(variant) as b:
        (_, ta, ma), (_, tb, mb) = next(a.messages(["/velodyne_points"])), next(b.messages(["/velodyne_points"]))
        assert ta == tb and np.array_equal(decode_pointcloud2(ma, 0).points, decode_pointcloud2(mb, 0).points)
        assert b.storage == "mcap"


def _ros1_old_format(source, target):
    """A file that starts as a ROS 1 bag of format 1.2 (pre-2010) does."""
    data = source.read_bytes()
    target.write_bytes(b"#ROSRECORD V1.2\n" + data[len(b"#ROSBAG V2.0\n") :])
    return target


def test_old_ros1_format_names_the_version_and_the_converter(tmp_path, sources):
    with pytest.raises(BagError, match=r"format 1\.2 .*`rosbag filter old\.bag new\.bag True`"):
        open_bag(_ros1_old_format(sources["ros1"], tmp_path / "old.bag"))


# --- real recordings, damaged in tmp copies -------------------------------------------------------


def _real_ros1(realdata):
    return [realdata / "embag_luminar" / "test.bag", realdata / "husky_odom" / "test1.bag"]


def _counts(path):
    with open_bag(path) as bag:
        return {t: sum(1 for _ in bag.receive_times([t])) for t in bag.topics}, bag.notes


@pytest.mark.parametrize("which", [0, 1])
def test_real_ros1_bags_read_in_every_compression_and_without_index(tmp_path, realdata, which):
    source = _real_ros1(realdata)[which]
    expected, _ = _counts(source)
    for compression in ("bz2", "lz4"):
        assert _counts(ros1_compressed(source, tmp_path / f"{compression}.bag", compression))[0] == expected
    unindexed = ros1_unindexed(source, tmp_path / "unindexed.bag")
    counts, notes = _counts(unindexed)
    assert counts == expected
    assert any(f"recovered {sum(expected.values())} messages" in n for n in notes)
    assert _counts(mcap_ros1_profile(source, tmp_path / "p.mcap"))[0] == expected


def test_real_ros1_bag_with_damaged_index_is_read_by_scanning_its_chunks(tmp_path, realdata):
    source = realdata / "husky_odom" / "test1.bag"
    expected, _ = _counts(source)
    data = bytearray(source.read_bytes())
    index_pos = struct.unpack_from("<Q", data, data.find(b"index_pos=") + 10)[0]
    data[index_pos + 4 : index_pos + 40] = b"\xff" * 36  # the first connection record of the index
    damaged = tmp_path / "damaged.bag"
    damaged.write_bytes(bytes(data))
    counts, notes = _counts(damaged)
    assert counts == expected
    assert any(n.startswith("the bag's index is damaged") and "recovered" in n for n in notes)


def test_real_ros1_bag_cut_short_keeps_the_chunks_before_the_cut(tmp_path, realdata):
    source = realdata / "husky_odom" / "test1.bag"
    expected, _ = _counts(source)
    cut = tmp_path / "cut.bag"
    cut.write_bytes(source.read_bytes()[: source.stat().st_size // 2])
    counts, notes = _counts(cut)
    assert 0.3 * sum(expected.values()) < sum(counts.values()) < sum(expected.values())
    assert any("recovered" in n and "the rest is lost" in n for n in notes), notes


def test_real_ros1_bag_cut_inside_the_header_is_one_line(tmp_path, realdata):
    cut = tmp_path / "cut.bag"
    cut.write_bytes((realdata / "embag_luminar" / "test.bag").read_bytes()[:3000])
    with pytest.raises(BagError, match=r"recovered no message.*`rosbag reindex`"):
        open_bag(cut)


def test_real_sqlite3_bag_with_empty_serialization_format(tmp_path, realdata):
    import sqlite3

    folder = tmp_path / "nebula"
    shutil.copytree(realdata / "nebula_vlp16", folder, ignore=shutil.ignore_patterns("*.pcd"))
    for p in folder.iterdir():
        p.chmod(0o644)
    metadata = folder / "metadata.yaml"
    metadata.write_text(metadata.read_text().replace("serialization_format: cdr", 'serialization_format: ""'))
    (db3,) = folder.glob("*.db3")
    with sqlite3.connect(db3) as db:
        db.execute("UPDATE topics SET serialization_format = ''")
    db.close()
    with open_bag(folder) as bag:
        assert sum(1 for _ in bag.messages(["/velodyne_packets"])) == 4
        assert any("serialization_format empty" in n for n in bag.notes)
