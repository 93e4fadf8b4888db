import subprocess
import sys
from pathlib import Path

import pytest
from hang import HANG
from typer.testing import CliRunner

from mplog.cli import app
from mplog.io.jsonfile import read_document

REPO = Path(__file__).resolve().parents[1]


def test_bench_sim_prints_real_time_factor_and_step_differences(tmp_path):
    out = tmp_path / "bench.json"
    result = CliRunner().invoke(
        app, ["bench", "sim", "--duration", "2", "--compare", "0.002,0.004", "--world", "open", "--output", str(out)]
    )
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert lines[0].startswith("time step 2 ms:") and "vs 2 ms: max position difference 0.00 cm" in lines[0]
    assert lines[1].startswith("time step 4 ms:")
    assert lines[-1].startswith("DART sim: 2 s simulated") and "x by CPU time (target 50x by CPU time:" in lines[-1]
    doc = read_document(out, "bench_sim", 1)
    assert doc["time_step"] == 0.002 and len(doc["runs"]) == 2 and doc["faults"]["left_speed_cap"] is None


def test_bad_fault_on_the_command_line_is_one_line_and_exit_2():
    proc = subprocess.run(
        [sys.executable, "-m", "mplog", "bench", "sim", "--duration", "1", "--fault", "left_cap=5"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=HANG,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1
    assert "unknown fault 'left_cap': valid names are left_speed_cap" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bench_friction_prints_one_row_per_coefficient():
    result = CliRunner().invoke(app, ["bench", "friction", "--frictions", "0.5,0.8"])
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert lines[1].split()[0] == "0.50" and lines[2].split()[0] == "0.80" and lines[3].startswith("friction sweep")
    # Below about 0.6 a start from rest is traction-limited: its acceleration is close to friction * g.
    assert float(lines[1].split()[3]) == pytest.approx(0.5 * 9.81, rel=0.05)
    # Then the heading sweep, one row per default heading: the floor has no preferred direction.
    assert len(lines) == 4 + 1 + 8 + 1 and lines[-1].startswith("heading sweep")
    spread = float(lines[-1].split("spread ")[1].split("%")[0])
    assert spread < 2.0


def test_bench_takes_a_robot_file(tmp_path):
    text = (REPO / "data" / "robots" / "jackal.toml").read_text()
    strong = tmp_path / "strong.toml"
    strong.write_text(text.replace("max_wheel_torque = 5.0", "max_wheel_torque = 10.0"))
    result = CliRunner().invoke(app, ["bench", "friction", "--frictions", "0.8", "--robot", str(strong)])
    assert result.exit_code == 0, result.output
    # With twice the torque a 10 kg payload costs little acceleration: measured 6.62 against 7.63 m/s^2 (the
    # stock 5 N m motors: 3.75 against 5.36). It still costs some, as accelerating moves the load onto the
    # rear wheels until even their doubled torque binds.
    _, _, _, healthy, loaded = result.output.splitlines()[1].split()
    assert 0.8 * float(healthy) < float(loaded) < float(healthy)
    broken = tmp_path / "broken.toml"
    broken.write_text(text.replace("max_wheel_torque = 5.0", "max_wheel_torque = -1.0"))
    result = CliRunner().invoke(app, ["bench", "sim", "--duration", "1", "--robot", str(broken)])
    assert result.exit_code != 0 and "max_wheel_torque must be a positive number" in str(result.exception)
