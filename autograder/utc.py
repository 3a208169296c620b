"""Instants as text, in the one form every file, row and message of the course uses:
ISO 8601 in UTC to the second with ``Z`` (``2014-11-21T08:00:00Z``). The bottom floor of the
package: it imports nothing of ours, so the store and every layer above may use it.
"""

from __future__ import annotations

from datetime import UTC, datetime

#: nbgrader's ``timestamp.txt`` form (``nbgrader.utils.parse_utc`` reads it back).
STAMP_FORMAT = "%Y-%m-%d %H:%M:%S.%f UTC"


def iso(when: datetime) -> str:
    """``2014-11-21T08:00:00Z``: the form the course files, the store and the CLI write.

    >>> iso(datetime(2014, 11, 21, 9, 0, 0, 999999, tzinfo=UTC))
    '2014-11-21T09:00:00Z'
    """
    return when.astimezone(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def now_iso() -> str:
    """The current instant in :func:`iso`'s form."""
    return iso(datetime.now(UTC))


def from_iso(text: str) -> datetime:
    """The aware UTC datetime of a stored instant (:func:`iso`'s form, or any ISO 8601 text
    with an offset, as older stores hold). ValueError on a time without a zone.

    >>> from_iso("2014-11-21T09:00:00Z").isoformat()
    '2014-11-21T09:00:00+00:00'
    >>> from_iso("2014-11-21T10:00:00.250+01:00").isoformat()
    '2014-11-21T09:00:00.250000+00:00'
    >>> from_iso("2014-11-21T09:00")
    Traceback (most recent call last):
    ...
    ValueError: '2014-11-21T09:00' is no stored instant: it has no time zone
    """
    when = datetime.fromisoformat(text.replace("Z", "+00:00"))
    if when.tzinfo is None:
        raise ValueError(f"{text!r} is no stored instant: it has no time zone")
    return when.astimezone(UTC)


def from_stamp(text: str) -> datetime | None:
    """The instant of a ``timestamp.txt`` (nbgrader's form, or ISO 8601 with a zone), or None
    when it is neither.

    >>> from_stamp("2014-11-21 09:00:00.000000 UTC").isoformat()
    '2014-11-21T09:00:00+00:00'
    >>> from_stamp("2014-11-21T10:00+01:00").isoformat(), from_stamp("Friday")
    ('2014-11-21T09:00:00+00:00', None)
    """
    text = text.strip()
    try:
        return datetime.strptime(text, STAMP_FORMAT).replace(tzinfo=UTC)
    except ValueError:
        try:
            return from_iso(text)
        except ValueError:
            return None
