"""The one exception type for failures caused by the user's input."""


class ScrewError(ValueError):
    """A failure the user can act on: bad file, bad URDF, unknown link, wrong values.

    The message is one line that names what is at fault and, where possible, what to type instead.
    The CLI turns it into exit code 2.

    Args:
        message: the one-line message; the library speaks of parameters (``tip``), never of CLI flags.
        param: the name of the parameter at fault (``"tip"``, ``"base"``, ``"q"``), if one is; the CLI maps it to
            its flag.
    """

    def __init__(self, message: str = "", *, param: str | None = None):
        super().__init__(message)
        self.param = param
