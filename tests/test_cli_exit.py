"""`python -m vphri_mj` ends with the exit status the command chose, whatever happened to a Ctrl-C on the way.

CPython marks a ``python -m`` run as "ended by an unhandled Ctrl-C" when a KeyboardInterrupt leaves an exec() or
eval() of a string, even if the program catches it later, and then ends the process by SIGINT after finalizing
(a parent sees -2 instead of the 130 the CLI chose: the interrupt test's "-2 after the 130 message"). The
methods of a dataclass or namedtuple are made by exec/eval when the module that defines one is imported, so
a Ctrl-C during a lazy import does it. Here that Ctrl-C is made to happen there, every time: the first exec
of a string once the command runs raises KeyboardInterrupt inside the executed code.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import vphri_mj

#: The directory vphri_mj is imported from here (the child imports the same one).
ROOT = Path(vphri_mj.__file__).resolve().parents[1]

#: Run as `python -m` (the path that checks the mark): arms the exec once the CLI's main() runs, then runs
#: vphri_mj as the main module.
WRAPPER = textwrap.dedent("""\
    import builtins
    import runpy
    import importlib
    cli = importlib.import_module("vphri_mj.cli.main")  # the module (vphri_mj.cli.main is also its function)

    real_exec, armed = builtins.exec, []

    def exec_(source, globals=None, locals=None, *args, **kwargs):
        if armed and isinstance(source, str) and not armed[0]:
            armed[0] = True  # once: a Ctrl-C that lands in the code a dataclass's decorator executes
            source = "raise KeyboardInterrupt"
        return real_exec(source, globals, locals, *args, **kwargs)

    builtins.exec = exec_
    build_parser = cli.build_parser

    def arm():
        armed.append(False)
        return build_parser()

    cli.build_parser = arm  # the CLI calls it before the command runs and imports its modules
    runpy.run_module("vphri_mj", run_name="__main__", alter_sys=True)
    """)


# a fresh Python process (the package imported anew, about 1-3 s of CPU): the slow tier, like other subprocess runs
@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="exit by signal (POSIX)")
def test_a_ctrl_c_caught_after_it_left_an_exec_still_ends_with_130(tmp_path):
    (tmp_path / "ctrl_c_in_exec.py").write_text(WRAPPER)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "ctrl_c_in_exec", "sweep", "speed-envelope", "--out", str(out)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])})
    # the CLI caught it, said so and chose 130; the process ends with that, not by SIGINT (-2)
    assert done.stderr.strip() == "vphri: interrupted; no partial output was left behind", done.stderr
    assert done.returncode == 130, done.returncode
    assert not out.exists()
