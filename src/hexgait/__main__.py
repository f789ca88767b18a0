"""``python -m hexgait`` and the ``hexgait`` command: the command line, ending cleanly whatever happens to it.

A Ctrl-C while the command line loads or runs ends it with one line and status 130 (a hardware walk handles its own
signals: a clean stop). A reader of standard output that goes away (``hexgait … | head``) ends it quietly; an
output that cannot be written (``> /dev/full``) ends it with one line.
"""

import os
import sys


def run() -> int:
    try:
        from hexgait.cli import main

        status = main()
        sys.stdout.flush()
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
    except BrokenPipeError:
        _silence_stdout()  # nothing more can reach the reader; the interpreter must not try at exit
        return 1
    except OSError as exc:
        if exc.errno is None or exc.filename is not None:
            raise
        _silence_stdout()
        sys.stderr.write(f"error: cannot write the output: {exc.strerror}\n")
        return 1
    return status


def _silence_stdout() -> None:
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


if __name__ == "__main__":
    raise SystemExit(run())
