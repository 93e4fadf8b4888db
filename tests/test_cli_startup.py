"""``mplog --help`` stays fast: the command line loads no numerical library until a command runs.

Checked as behaviour (which modules a fresh interpreter has loaded), not as a timing; the time itself is
measured as the docs' development page says."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("numpy", "scipy", "matplotlib", "sklearn", "dartpy", "kiss_icp")


def _loaded_after(code: str) -> set[str]:
    """Top-level packages a fresh interpreter has imported after running ``code``."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}})))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    return set(json.loads(out.splitlines()[-1]))


def test_importing_the_cli_loads_no_numerical_library_nor_rich() -> None:
    loaded = _loaded_after("import mplog.cli")
    assert "mplog" in loaded and "typer" in loaded
    assert loaded.isdisjoint((*HEAVY, "rich")), sorted(loaded.intersection((*HEAVY, "rich")))


def test_help_of_every_command_group_loads_no_numerical_library() -> None:
    for argv in (["--help"], ["bench", "--help"], ["library", "--help"], ["navigate", "--help"]):
        code = (
            "import contextlib, io, sys\n"
            f"sys.argv = ['mplog', *{argv!r}]\n"
            "from mplog.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()) as shown:\n"
            "    try:\n"
            "        main()\n"
            "    except SystemExit as end:\n"
            "        assert end.code in (0, None), end.code\n"
            "assert 'Usage' in shown.getvalue()\n"
        )
        loaded = _loaded_after(code)
        assert loaded.isdisjoint(HEAVY), (argv, sorted(loaded.intersection(HEAVY)))
