"""The one error type a user sees: a clear line naming the file, field or option at fault."""


class InputError(Exception):
    """Bad user input (a file, key, value or option). The CLI prints it and exits with status 2."""
