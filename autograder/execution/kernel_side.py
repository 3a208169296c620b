"""Functions the grader runs inside the student's kernel, kept as code so they are linted and
tested.

The kernel cannot import this package (the sandbox hides it), so nothing here is imported
there: :func:`autograder.execution.exports.kernel_function` reads a function's code from this
file (without its docstring) and renames it for the kernel, where the export's own cell defines
it; the values of a run (the byte limit) are arguments of the call, never spliced into the text.
Each function therefore imports what it needs in its body (the kernel's namespace gets the
function's name and nothing else), must not call itself or another function of this file by
name, and carries no annotations (the kernel would evaluate them at the ``def``, without this
file's imports).

Examples
--------
>>> import numpy as np
>>> dump_json({"q": np.array([1.5, 2.0]), "n": np.int64(3)}, 0)
'{"q": [1.5, 2.0], "n": 3}'
"""


def dump_json(value, limit):
    """``value`` as JSON text, the form an export's value leaves the kernel in.

    Parameters
    ----------
    value
        The export's value. numpy arrays and scalars (the usual answer types) become lists
        and Python scalars; NaN and the infinities are kept (``NaN``, ``Infinity``).
    limit
        Bytes of JSON (UTF-8) allowed, 0 for no limit. A larger value is refused here, so an
        honest huge answer gets a clear error instead of a reply too large for the grader's
        sockets (the grader checks the size again).

    Returns
    -------
    str
        The JSON text.

    Raises
    ------
    TypeError
        For anything that is not JSON-plain data or numpy (a set, a sympy expression, ...).
    ValueError
        For a value over ``limit``.

    Examples
    --------
    >>> dump_json([float("nan"), 1], 0)
    '[NaN, 1]'
    >>> dump_json("x" * 10, 5)
    Traceback (most recent call last):
    ...
    ValueError: the value is larger than 5 bytes of JSON
    """
    import json  # in the body: the kernel defines only this function, under its own name

    def plain(o):
        if type(o).__module__ == "numpy" and hasattr(o, "tolist"):
            return o.tolist()
        raise TypeError(f"a {type(o).__name__} is not JSON-plain data")

    text = json.dumps(value, allow_nan=True, default=plain)
    if limit and len(text.encode("utf-8", "replace")) > limit:
        raise ValueError(f"the value is larger than {limit} bytes of JSON")
    return text


def figure_png(figure, limit):
    """A matplotlib figure as base64 PNG text at 60 dpi, or None when the PNG is too large.

    Parameters
    ----------
    figure
        Anything with matplotlib's ``savefig(file, format=..., dpi=...)``.
    limit
        The PNG must be smaller than this many bytes, else None: the feedback shows no
        picture rather than a huge one.

    Returns
    -------
    str or None
        The PNG file's bytes in base64, or None.
    """
    import base64  # in the body, as in dump_json: no module names left in the kernel
    import io

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=60)
    return base64.b64encode(buffer.getvalue()).decode() if buffer.tell() < limit else None
