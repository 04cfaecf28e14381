"""The one exception type for failures caused by the user's input, and the hint that names what to type instead."""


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


def did_you_mean(name: str, options) -> str:
    """``"; did you mean a, b?"`` with up to three close matches of ``name`` among ``options``, else ``""``.

    Only the close ones: a match far below the best (``wrist_1_joint`` beside ``elbow_joint`` for ``elbw_joint``)
    is left out, as a person reading the list would skip it.

    Example:
        >>> did_you_mean("panda_link8", ["panda_link7", "panda_hand", "panda_link0"])
        '; did you mean panda_link7, panda_link0?'
        >>> did_you_mean("elbw_joint", ["shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint"])
        '; did you mean elbow_joint?'
        >>> did_you_mean("xyz", ["shoulder", "elbow"])
        ''
    """
    import difflib  # only for a name not found: the start-up of every command goes without it

    near = difflib.get_close_matches(name, list(options), n=3)
    if near:
        best = difflib.SequenceMatcher(None, name, near[0]).ratio()
        near = [x for x in near if difflib.SequenceMatcher(None, name, x).ratio() >= best - 0.15]
    return f"; did you mean {', '.join(near)}?" if near else ""
