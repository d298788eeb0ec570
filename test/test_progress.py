"""The shared progress bar: drawn on a terminal, silent elsewhere (CI logs, pipes)."""
import fcntl
import io
import os
import pty
import select
import struct
import termios

from sit_controller.progress import progress


def test_progress_is_silent_off_a_terminal():
    log = io.StringIO()                                  # not a terminal, like CI's captured stderr
    for _ in progress(range(5), desc='quiet', file=log):
        pass
    assert log.getvalue() == ''


def test_progress_is_drawn_on_a_terminal():
    main_fd, terminal_fd = pty.openpty()
    fcntl.ioctl(terminal_fd, termios.TIOCSWINSZ, struct.pack('HHHH', 24, 100, 0, 0))   # a 100-column terminal
    with os.fdopen(terminal_fd, 'w') as terminal:
        with progress(total=10, desc='soak', unit='s', file=terminal) as bar:
            bar.update(4)
        terminal.flush()
        drawn = ''
        while select.select([main_fd], [], [], 0.5)[0]:
            drawn += os.read(main_fd, 4096).decode(errors='replace')
    os.close(main_fd)
    assert 'soak' in drawn and '10' in drawn
