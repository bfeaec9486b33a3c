"""The one exception type the command line turns into ``error: ...`` and exit status 2."""


class UserError(Exception):
    """Bad input from the user: a file, field or value at fault. The message names it, in one line."""
