"""The default progress display: one line on stderr, redrawn in place on a terminal."""

import sys
import time


class TextProgress:
    """``update(text, fraction=None)`` redraws the line (a bar when the fraction is known);
    ``close()`` ends it. Off a terminal (a log, a notebook's captured stderr) a line is printed
    when the text changes, at most every ``interval`` seconds, so that logs stay short."""

    def __init__(self, label, stream=None, width=24, interval=2.0):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.interval = interval
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last_text = None
        self._last_time = 0.0
        self._drawn = 0

    def _line(self, text, fraction):
        if fraction is None:
            return f"{self.label}: {text}"
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(round(fraction * self.width))
        return f"{self.label}: [{'#' * filled}{'.' * (self.width - filled)}] {text}"

    def update(self, text, fraction=None):
        line = self._line(text, fraction)
        if self.tty:
            self.stream.write("\r" + line + " " * max(0, self._drawn - len(line)))
            self._drawn = len(line)
        else:
            now = time.monotonic()
            if text == self._last_text or now - self._last_time < self.interval:
                return
            self.stream.write(line + "\n")
            self._last_time = now
        self._last_text = text
        self.stream.flush()

    def close(self, text=None):
        if text is not None:
            self._last_time = 0.0
            self._last_text = None
            self.update(text, None)
        if self.tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
        self._drawn = 0


def job_text(job):
    """A job's state with its live Ipopt progress, as the progress line shows it."""
    text = job.get("state", "?")
    progress = job.get("progress")
    if progress:
        text += (f"  iteration {progress['iteration']}  objective {progress['objective']:.6e}"
                 f"  violation {progress['constraint_violation']:.2e}  {progress['elapsed_seconds']:.1f} s")
    if job.get("error"):
        text += f"  ({job['error']})"
    return text
