"""The one error type of bad input: a parameter, a name or a file field outside what is allowed.
The command line prints its message as one line and exits 2."""


class ParameterError(ValueError):
    """A parameter outside its allowed range; the message names the field and the range."""
