"""The signal policy of manipulator_common.runtime, in child processes (no ROS)."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest

PROGRAM = textwrap.dedent("""
    import sys, threading, time
    from manipulator_common.runtime import STOP, run_main, shielded, on_forced_exit
    mode = sys.argv[1]
    def main(_):
        if mode == "stuck":   # says when the first request was taken (the main loop never looks)
            threading.Thread(target=lambda: STOP.wait() and print("REQUESTED", flush=True),
                             daemon=True).start()
        print("READY", flush=True)
        if mode == "cooperative":          # looks at the stop request between steps
            try:
                while True:
                    STOP.check()
                    time.sleep(0.01)
            finally:
                print("FINALLY", flush=True)
        elif mode == "stuck":              # never looks: the forced exit ends it
            on_forced_exit(lambda: print("HOOK", flush=True))
            while True:
                time.sleep(0.01)
        elif mode == "shielded":           # a long write in progress when the forced exit comes
            with shielded():
                time.sleep(STOP.grace_s + 0.5)
                print("WRITE DONE", flush=True)
            while True:
                time.sleep(0.01)
        return 3
    sys.exit(run_main(main, prog="prog"))
""")


def start(tmp_path, mode):
    script = tmp_path / "prog.py"
    script.write_text(PROGRAM)
    p = subprocess.Popen([sys.executable, str(script), mode], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "READY"
    return p


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_cooperative_program_unwinds_through_finally_with_exit_0(tmp_path, sig):
    p = start(tmp_path, "cooperative")
    t0 = time.monotonic()
    p.send_signal(sig)
    out, err = p.communicate(timeout=10)
    assert p.returncode == 0 and time.monotonic() - t0 < 1.0
    assert "FINALLY" in out and "Traceback" not in err
    assert f"prog: interrupted by {signal.Signals(sig).name}" in err


def test_a_program_that_never_looks_is_ended_by_the_forced_exit(tmp_path):
    p = start(tmp_path, "stuck")
    t0 = time.monotonic()
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=10)
    dt = time.monotonic() - t0
    assert p.returncode == 0 and 3.5 < dt < 5.0, dt
    assert "HOOK" in out and "Traceback" not in err


def test_a_second_signal_exits_at_once(tmp_path):
    p = start(tmp_path, "stuck")
    p.send_signal(signal.SIGINT)
    # the second signal only once the first has been handled (two pending SIGINTs are one)
    assert p.stdout.readline().strip() == "REQUESTED"
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    p.communicate(timeout=10)
    assert p.returncode == 0 and time.monotonic() - t0 < 1.0


def test_the_forced_exit_lets_a_shielded_write_finish_for_up_to_a_second(tmp_path):
    p = start(tmp_path, "shielded")
    p.send_signal(signal.SIGTERM)
    out, _ = p.communicate(timeout=10)
    assert p.returncode == 0 and "WRITE DONE" in out
