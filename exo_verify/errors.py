"""Exceptions shared by every part of exo-verify.

Every problem caused by what a user supplied (a file, a gain, an option) is raised
as :class:`InputError` with a one-line message that names the file or option, the
field and what is wrong.  The command line turns it into that one line on stderr and
exit status 2; no traceback is shown and nothing is written.
"""


class InputError(ValueError):
    """Unusable user input. ``str(err)`` is a single line meant for the user."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))
