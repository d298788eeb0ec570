"""The diagnostic levels every node reports, the vocabulary of diagnostic_msgs/DiagnosticStatus
(OK, WARN, ERROR): the pure rules (the supervisor, the guard's rules, the simulated forwarder) return a
Level, the nodes turn it into the message's byte (ros.diagnostics)."""
import enum


class Level(enum.StrEnum):
    """A diagnostic level; its value is DiagnosticStatus's name for it."""

    OK = 'OK'
    WARN = 'WARN'
    ERROR = 'ERROR'
