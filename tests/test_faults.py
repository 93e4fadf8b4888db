import json
import math

import pytest

from mplog.cli.options import faults_from_options
from mplog.errors import ConfigError
from mplog.sim.faults import NOMINAL_FRICTION, Faults


def test_defaults_are_healthy():
    f = Faults()
    assert f.is_nominal and f.describe() == "healthy"
    assert f.wheel_speed_caps == (None, None, None, None)
    assert f.wheel_radius_scales == (1.0, 1.0, 1.0, 1.0)
    assert f.friction == NOMINAL_FRICTION and f.torque_scale == 1.0 and f.payload_kg == 0.0


def test_parse_cli_specs():
    f = Faults.parse(["left_speed_cap=5", "payload_kg=10", "payload_offset=0.1 0 0.05", "wheel_radius_scale_rl=0.9"])
    assert f.left_speed_cap == 5.0 and f.right_speed_cap is None
    assert f.wheel_speed_caps == (5.0, None, 5.0, None)
    assert f.payload_offset == (0.1, 0.0, 0.05)
    assert f.wheel_radius_scales == (1.0, 1.0, 0.9, 1.0)
    assert not f.is_nominal
    assert Faults.parse(["payload_offset=0.1,0,-0.05"]).payload_offset == (0.1, 0.0, -0.05)
    # Later specs win, and 'none' removes a cap set by a base.
    assert Faults.parse(["right_speed_cap=4", "right_speed_cap=3"]).right_speed_cap == 3.0
    assert Faults.parse(["left_speed_cap=none"], base=f).left_speed_cap is None
    assert Faults.parse([], base=f) == f


def test_describe_names_what_differs():
    text = Faults.parse(["left_speed_cap=5", "payload_kg=10", "payload_offset=0.1 0 0.05"]).describe()
    assert text == "left_speed_cap=5 rad/s, payload 10 kg at (0.1, 0, 0.05) m"
    assert "\n" not in Faults.parse(["friction=0.3", "torque_scale=0.5"]).describe()


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("bogus=1", "unknown fault 'bogus': valid names are left_speed_cap, right_speed_cap"),
        ("left_speed_cap", "not NAME=VALUE; valid names are left_speed_cap"),
        ("=3", "not NAME=VALUE"),
        ("left_speed_cap=fast", "'fast' is not a number"),
        ("left_speed_cap=-5", "must be greater than 0"),
        ("left_speed_cap=0", "must be greater than 0"),
        ("right_speed_cap=nan", "not a finite number"),
        ("payload_kg=-1", "must not be negative"),
        ("payload_kg=inf", "not a finite number"),
        ("torque_scale=0", "must be greater than 0"),
        ("friction=-0.2", "must be greater than 0"),
        ("wheel_radius_scale_fl=0.2", "outside 0.5..1.5"),
        ("wheel_radius_scale_fr=x", "not a number"),
        ("payload_offset=0.1 0", "expected three numbers"),
        ("payload_offset=a b c", "not a number"),
    ],
)
def test_bad_specs_are_one_line_config_errors(spec, message):
    with pytest.raises(ConfigError, match=message) as info:
        Faults.parse([spec])
    assert "\n" not in str(info.value)


def test_unknown_name_lists_every_valid_name():
    with pytest.raises(ConfigError) as info:
        Faults.parse(["payload=3"])
    for name in Faults.names():
        assert name in str(info.value)


def test_dict_roundtrip_is_json_ready():
    f = Faults.parse(["right_speed_cap=5", "payload_kg=7.5", "payload_offset=-0.1 0 0.1", "friction=0.5"])
    d = f.to_dict()
    assert set(d) == set(Faults.names())
    assert d["left_speed_cap"] is None and d["payload_offset"] == [-0.1, 0.0, 0.1]
    assert Faults.from_dict(json.loads(json.dumps(d))) == f
    assert Faults.from_dict({}) == Faults()
    with pytest.raises(ConfigError, match="unknown fault 'speed'"):
        Faults.from_dict({"speed": 1})


def test_load_toml(tmp_path):
    path = tmp_path / "faults.toml"
    path.write_text("left_speed_cap = 5\npayload_kg = 10\npayload_offset = [0.1, 0.0, 0.05]\nfriction = 0.6\n")
    f = Faults.load(path)
    assert f == Faults.parse(["left_speed_cap=5", "payload_kg=10", "payload_offset=0.1 0 0.05", "friction=0.6"])
    # The CLI's --fault goes over --faults.
    combined = faults_from_options(path, ["left_speed_cap=none", "torque_scale=0.5"])
    assert combined.left_speed_cap is None and combined.payload_kg == 10 and combined.torque_scale == 0.5
    assert faults_from_options(None, None) == Faults()


def test_bad_toml_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        Faults.load(tmp_path / "missing.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("left_speed_cap = = 5\n")
    with pytest.raises(ConfigError, match=r"broken\.toml"):
        Faults.load(broken)
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("left_cap = 5\n")
    with pytest.raises(ConfigError, match=r"unknown.toml: unknown fault 'left_cap': valid names are"):
        Faults.load(unknown)
    wrong = tmp_path / "wrong.toml"
    wrong.write_text("payload_kg = true\n")
    with pytest.raises(ConfigError, match="payload_kg: True is not a number"):
        Faults.load(wrong)
    assert math.isclose(Faults(payload_kg=3).payload_kg, 3.0)
