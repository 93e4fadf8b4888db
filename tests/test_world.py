import numpy as np
import pytest

from mplog.errors import ConfigError
from mplog.grid import OCCUPIED
from mplog.world import World


def room_world(**extra):
    doc = {"name": "room", "room": {"center": [0, 0], "size": [4.0, 6.0], "wall_height": 2.0, "wall_thickness": 0.1}}
    doc.update(extra)
    return World.from_dict(doc)


def test_builtin_worlds_have_free_space_where_promised():
    lab = World.load("lab")
    assert 6 <= len(lab.boxes) - 4 + len(lab.cylinders) <= 10
    assert lab.bounds[1] - lab.bounds[0] == pytest.approx(10.3)
    for p in [(0.0, 0.0), (3.0, 2.0), (3.0, -2.0)]:
        assert not lab.overlaps_square(np.array(p), 0.6), p
    open_ = World.load("open")
    assert open_.bounds[1] - open_.bounds[0] == pytest.approx(20.3)


def test_ray_cast_matches_analytic_distances_in_a_box_room():
    w = room_world()
    origin = np.array([[0.5, -1.0, 0.4]])
    dirs = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, -1], [0, 0, 1]], float)
    r = w.ray_cast(origin, dirs, 100.0)
    assert np.allclose(r[:5], [1.5, 2.5, 4.0, 2.0, 0.4])
    assert np.isinf(r[5])
    # A slanted ray onto the floor, and one that leaves over the top of a wall.
    down = np.array([[np.cos(-0.4), 0.0, np.sin(-0.4)]])
    assert w.ray_cast(origin, down, 100.0)[0] == pytest.approx(0.4 / np.sin(0.4))
    up = np.array([[np.cos(1.0), 0.0, np.sin(1.0)]])
    assert np.isinf(w.ray_cast(origin, up, 100.0)[0])
    assert np.isinf(w.ray_cast(origin, dirs[:1], 1.0)[0]), "max range"


def test_ray_cast_cylinder_side_and_top_and_rotated_box():
    w = room_world(
        cylinder=[{"center": [1.0, 0.0], "radius": 0.25, "height": 0.3}],
        box=[{"center": [-1.0, 0.0], "size": [0.4, 0.4, 1.0], "yaw": np.pi / 4}],
    )
    o = np.array([[0.0, 0.0, 0.2]])
    r = w.ray_cast(o, np.array([[1.0, 0, 0], [-1.0, 0, 0]]), 10)
    assert r[0] == pytest.approx(0.75)
    assert r[1] == pytest.approx(1.0 - 0.2 * np.sqrt(2))
    above = np.array([[1.0, 0.0, 1.0]])
    assert w.ray_cast(above, np.array([[0, 0, -1.0]]), 10)[0] == pytest.approx(0.7)


def test_occupancy_grid_is_conservative_for_thin_walls_at_any_resolution():
    w = room_world()
    for res in (0.05, 0.2, 0.35):
        g = w.occupancy_grid(res)
        # Walk a line across the room: every crossing of a wall must hit an occupied cell.
        ys = np.arange(w.bounds[2], w.bounds[3], res / 4)
        values = g.value_at(np.stack([np.zeros_like(ys), ys], -1), outside=OCCUPIED)
        assert values[0] == OCCUPIED and values[-1] == OCCUPIED
        assert g.value_at(np.array([0.0, 0.0])) == 0


def test_bad_world_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="unknown world"):
        World.load("atlantis")
    with pytest.raises(ConfigError, match="positive"):
        room_world(cylinder=[{"center": [0, 0], "radius": -1, "height": 1}])
    f = tmp_path / "w.toml"
    f.write_text("name = 'x'\n[[box]]\ncenter = [0, 0]\n")
    with pytest.raises(ConfigError, match="incomplete"):
        World.load(f)


def test_to_dict_round_trips_through_from_dict():
    lab = World.load("lab")
    again = World.from_dict(lab.to_dict())
    assert again == lab


def test_ray_hits_report_surface_and_outward_normals():
    w = room_world(
        cylinder=[{"center": [1.0, 0.0], "radius": 0.25, "height": 0.3}],
        box=[{"center": [-1.0, 0.0], "size": [0.4, 0.4, 1.0], "yaw": np.pi / 4}],
    )
    o = np.array([[0.0, 0.0, 0.2]])
    dirs = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0], [0, 0, 1.0]])
    hits = w.ray_hits(o, dirs, 10.0)
    assert np.allclose(hits.range[:4], w.ray_cast(o, dirs, 10.0)[:4])
    n_boxes = len(w.boxes)
    assert list(hits.surface) == [1 + n_boxes, n_boxes, 3, 0, -1]
    assert np.allclose(hits.normal[0], [-1, 0, 0]), "cylinder side faces the ray"
    assert np.allclose(hits.normal[1], [np.sqrt(0.5), np.sqrt(0.5), 0]), "rotated box face"
    assert np.allclose(hits.normal[2], [0, -1, 0]), "inner face of the +y wall"
    assert np.allclose(hits.normal[3], [0, 0, 1]) and np.allclose(hits.normal[4], 0)
    top = w.ray_hits(np.array([[1.0, 0.1, 1.0]]), np.array([[0, 0, -1.0]]), 10.0)
    assert top.range[0] == pytest.approx(0.7) and np.allclose(top.normal[0], [0, 0, 1])


def _map_file(tmp_path, data: np.ndarray, resolution: float = 0.1, origin=(-1.0, -2.0)):
    from mplog.grid import OccupancyGrid
    from mplog.io.map_files import save_map

    return save_map(tmp_path / "map.yaml", OccupancyGrid(data.astype(np.int8), resolution, origin))[1]


def test_a_map_yaml_is_a_world_whose_occupied_cells_are_few_boxes(tmp_path):
    from mplog.grid import FREE, UNKNOWN

    data = np.full((30, 40), FREE)
    data[0, :] = data[-1, :] = OCCUPIED  # two walls: one box each
    data[5:25, 10:13] = OCCUPIED  # a pillar three cells wide: one box
    data[12, 30] = OCCUPIED  # a lone cell
    data[20:, 35:] = UNKNOWN
    world = World.load(_map_file(tmp_path, data))
    assert len(world.boxes) == 4 and not world.cylinders
    assert world.bounds == pytest.approx((-1.0, 3.0, -2.0, 1.0))
    assert "occupied cells are static obstacles" in world.note and "unknown cells are open floor" in world.note
    pillar = max(world.boxes, key=lambda b: b.size[1])
    assert pillar.center == pytest.approx((-1.0 + 1.15, -2.0 + 1.5)) and pillar.size[:2] == pytest.approx(
        (0.3, 2.0), abs=1e-5
    )
    # One description for everything: the ground-truth grid is the map's occupied cells, not a cell more.
    truth = world.occupancy_grid(0.1)
    assert np.array_equal(truth.data[:30, :40] == OCCUPIED, data == OCCUPIED)
    hits = world.ray_cast(np.array([[0.5, 0.0, 0.1]]), np.array([[-1.0, 0.0, 0.0]]), 10.0)
    assert hits[0] == pytest.approx(0.5 - (-1.0 + 1.3), abs=1e-5), "the ray caster sees the pillar's face"


def test_a_robot_simulates_among_a_maps_obstacles(tmp_path):
    from mplog.grid import FREE
    from mplog.robot import Robot
    from mplog.sim.dart_robot import SkidSteerSim

    data = np.full((20, 40), FREE)
    data[:, 25] = OCCUPIED  # a wall across the way, 1.5 m ahead of the start
    sim = SkidSteerSim(Robot.load("neato"), World.load(_map_file(tmp_path, data, origin=(-1.0, -1.0))))
    rec = sim.step(0.3, 0.0, 8.0)
    assert rec.collided and rec.poses[-1, 0] < 1.5 - 0.16 + 0.01, "DART's collision shapes are the map's cells"


def test_a_broken_map_is_a_clear_error(tmp_path):
    from mplog.errors import InputError

    bad = tmp_path / "map.yaml"
    bad.write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(InputError, match="does not exist"):
        World.load(bad)
