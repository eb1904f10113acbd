"""Child processes as a shell's foreground job starts them.

A process started in the background by a non-interactive shell (`cmd &`) inherits
SIGINT ignored, and Python then never turns SIGINT into KeyboardInterrupt; the tests
that send SIGINT start their children with it at its default, as a terminal's
foreground job has it."""

import signal


def sigint_default():
    """preexec_fn for subprocess.Popen: SIGINT back to its default disposition."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
