"""The one error a command reports as a sentence (``error: ...``, exit 1). The bottom floor of
the package: every layer raises it, and it imports nothing of ours."""


class CourseError(RuntimeError):
    """A problem with the course directory or a command's input (the message names it)."""
