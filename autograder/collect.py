"""``collect``: store a submission as nbgrader expects it, from a notebook or an LMS zip.

Every version is kept: ``submitted/<student>/<A>/versions/<YYYYmmddTHHMMSSZ>-<sha8>.ipynb``
with ``versions/index.json`` (submission time, where the time came from, sha256, when and
from which file it was collected). The version with the latest submission time (compared at
the zip format's two-second resolution; ties: the one collected last) is copied to
``<A>.ipynb`` with its ``timestamp.txt``: what ``grade`` and
nbgrader read. A notebook collected before versions existed is kept as a version first.

The submission time is what the instructor has: ``--submitted-at`` for a single notebook
(else the time of collection, and ``collect`` says so); for a zip member, the UTC time of its
Info-ZIP extended-timestamp field when the zip has one, else its DOS date read in
``zip_timezone``.

Whose file is it? (:func:`student_of`) The member's first path part (a folder, or the file
name) is read against the assignment's roster, longest match first: ``<id>`` or ``<id>_...``
for every roster id, Canvas's ``<name>_[LATE_]<user id>_<submission id>_<file>`` against the
roster's ``lms_id``, Moodle's ``<Full Name>_<participant id>_assignsubmission_file_...``
against its ``name`` and ``lms_id`` (as Moodle's ``mod/assign`` ``download_submissions``
names them: a folder ``..._file_/`` per student by default, or one flat file name; Moodle
turns ``_`` in a name into a space, and its participant id is the assignment's, not the user
id). No match, or two students matched equally long, refuses
the whole zip, naming the member. A zip is checked whole before anything is stored.
"""

from __future__ import annotations

import hashlib
import json
import re
import struct
import zipfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

from . import registry
from . import roster as roster_file
from .course import Course, CourseError, check_student_id, write_bytes, write_json
from .deadlines import STAMP_FORMAT, iso, parse_time, read_stamp
from .settings import MAX_SUBMISSION_BYTES as MAX_BYTES
from .settings import ZIP_TIMEZONE

_CANVAS = re.compile(r"^[^_]+_(?:LATE_)?(\d+)_(\d+)_.+$")
_MOODLE = re.compile(r"^(.+?)_(\d+)_assignsubmission_[a-z]+_")
_EXTENDED_TIMESTAMP = 0x5455  # Info-ZIP "UT" extra field: a UTC modification time


@dataclass
class Stored:
    """What ``collect`` did with one file."""

    student: str
    path: Path  # the current notebook, what grade reads
    version: Path  # this file's version
    submitted: datetime
    time_from: str
    current: bool  # this version is the one graded
    new: bool  # False: the same bytes and time were stored before

    def sentence(self) -> str:
        what = "stored" if self.new else "already stored"
        graded = ("graded: this version" if self.current
                  else "an older version: the graded one is newer")
        return (f"{self.student}: {what} {self.version.name}, submitted {iso(self.submitted)} "
                f"({self.time_from}); {graded}")


# ---------------------------------------------------------------------- whose file
def _keys(roster: dict[str, dict[str, str]]) -> list[tuple[str, str, str]]:
    keys = []
    for student, fields in roster.items():
        keys.append(("id", student, student))
        for f in ("name", "lms_id"):
            if fields.get(f):
                keys.append((f, fields[f], student))
    return keys


def student_of(member: str, roster: dict[str, dict[str, str]]) -> str:
    """The roster student a zip member belongs to (longest match), or CourseError.

    >>> r = {"jo": {}, "jo_smith": {}, "ann": {"lms_id": "4411", "name": "Ann Lee"}}
    >>> student_of("jo_smith_attempt.ipynb", r), student_of("jo/a.ipynb", r)
    ('jo_smith', 'jo')
    >>> student_of("leeann_LATE_4411_9001_gearbox.ipynb", r)
    'ann'
    >>> student_of("Ann Lee_17_assignsubmission_file_/gearbox.ipynb", r)  # Moodle's folders
    'ann'
    >>> student_of("Ann Lee_17_assignsubmission_file_gearbox.ipynb", r)  # "download as files"
    'ann'
    >>> student_of("Bo Ng_18_assignsubmission_file_/a.ipynb", {"bo": {"name": "Bo_Ng"}})
    'bo'
    """
    parts = Path(member).parts
    top = parts[0] if parts else ""
    stem = top[:-len(".ipynb")] if len(parts) == 1 and top.endswith(".ipynb") else top
    found: dict[str, int] = {}  # student -> longest key that matched
    for kind, key, student in _keys(roster):
        hit = False
        if kind == "id":
            hit = stem == key or stem.startswith(key + "_")
        elif kind == "lms_id":
            m = _CANVAS.match(top) or _MOODLE.match(top)
            hit = bool(m) and (m.group(1) == key if m.re is _CANVAS else m.group(2) == key)
        elif kind == "name":  # Moodle writes a name's "_" as a space
            m = _MOODLE.match(top)
            hit = bool(m) and m.group(1) == key.replace("_", " ")
        if hit:
            found[student] = max(found.get(student, 0), len(key))
    if not found:
        guess = re.split(r"[_/]", stem, maxsplit=1)[0] or member
        raise CourseError(f"{member!r} names no student on the roster ({guess} is not on the "
                          "roster)")
    best = max(found.values())
    tied = sorted(s for s, n in found.items() if n == best)
    if len(tied) > 1:
        raise CourseError(f"{member!r} matches {' and '.join(tied)} equally: rename the file "
                          "to one student's id")
    return tied[0]


# ---------------------------------------------------------------------- submission times
def member_time(info: zipfile.ZipInfo, zone: str = ZIP_TIMEZONE) -> tuple[datetime, str]:
    """``(time, where it came from)`` of a zip member.

    >>> info = zipfile.ZipInfo("a.ipynb", date_time=(2014, 11, 21, 9, 30, 0))
    >>> [iso(t) for t in [member_time(info)[0], member_time(info, "Europe/Rome")[0]]]
    ['2014-11-21T09:30:00Z', '2014-11-21T08:30:00Z']
    """
    extra = info.extra
    i = 0
    while i + 4 <= len(extra):
        tag, size = struct.unpack("<HH", extra[i:i + 4])
        body = extra[i + 4:i + 4 + size]
        if tag == _EXTENDED_TIMESTAMP and len(body) >= 5 and body[0] & 1:
            (mtime,) = struct.unpack("<i", body[1:5])
            return datetime.fromtimestamp(mtime, UTC), "the zip member's UTC time"
        i += 4 + size
    try:
        tz = ZoneInfo(zone)
    except (ZoneInfoNotFoundError, ValueError):
        raise CourseError(f"unknown time zone {zone!r} (e.g. UTC, Europe/Rome)") from None
    try:
        local = datetime(*info.date_time, tzinfo=tz)
    except ValueError:
        raise CourseError(f"{info.filename!r}: the zip's date {info.date_time} is no date") \
            from None
    return local.astimezone(UTC), f"the zip member's date, read in {zone}"


# ---------------------------------------------------------------------- storing versions
def _index_path(course: Course, assignment: str, student: str) -> Path:
    return course.submission_path(assignment, student).parent / "versions" / "index.json"


def versions(course: Course, assignment: str, student: str) -> list[dict[str, str]]:
    """The stored versions of a submission, oldest submission time first."""
    path = _index_path(course, assignment, student)
    if not path.exists():
        return []
    try:
        entries = json.loads(path.read_text())
    except ValueError as exc:
        raise CourseError(f"{path}: corrupt version index ({exc})") from None
    return sorted(entries, key=_order)


def _order(entry: dict[str, str]) -> tuple[int, str]:
    """Submission time at the zip format's two-second resolution, then collection order: a
    zip member written a second after a collect is not taken for an older file.

    >>> e = {"collected_at": "2014-11-21T09:00:05"}
    >>> _order(e | {"submitted_at": "2014-11-21T09:00:01Z"}) == \\
    ...     _order(e | {"submitted_at": "2014-11-21T09:00:00Z"})
    True
    """
    return int(parse_time(entry["submitted_at"]).timestamp()) // 2, entry["collected_at"]


def _add_version(course: Course, assignment: str, student: str, data: bytes,
                 when: datetime, time_from: str, origin: str) -> tuple[Path, bool]:
    folder = course.submission_path(assignment, student).parent / "versions"
    sha = hashlib.sha256(data).hexdigest()
    name = f"{when.strftime('%Y%m%dT%H%M%SZ')}-{sha[:8]}.ipynb"
    path = folder / name
    entries = versions(course, assignment, student)
    if path.exists():
        if path.read_bytes() != data:
            raise CourseError(f"{origin}: {path} exists with other bytes; nothing was stored")
        return path, False
    write_bytes(path, data)
    entries.append({"file": name, "submitted_at": iso(when), "time_from": time_from,
                    "sha256": sha, "collected_at": datetime.now(UTC).isoformat(),
                    "origin": origin})
    write_json(_index_path(course, assignment, student), entries)
    return path, True


def _keep_legacy(course: Course, assignment: str, student: str) -> None:
    """A notebook stored before versions existed becomes a version before anything else."""
    current = course.submission_path(assignment, student)
    if not current.exists() or _index_path(course, assignment, student).exists():
        return
    when = read_stamp(current.parent)
    source = "its timestamp.txt"
    if when is None:
        when = datetime.fromtimestamp(current.stat().st_mtime, UTC).replace(microsecond=0)
        source = "the file's modification time"
    _add_version(course, assignment, student, current.read_bytes(), when,
                 f"stored before versions were kept; {source}", str(current))


def _update_current(course: Course, assignment: str, student: str) -> str:
    """Copy the latest version to ``<A>.ipynb`` + ``timestamp.txt``; its file name."""
    latest = versions(course, assignment, student)[-1]
    current = course.submission_path(assignment, student)
    data = (current.parent / "versions" / latest["file"]).read_bytes()
    stamp = parse_time(latest["submitted_at"]).strftime(STAMP_FORMAT)
    if not current.exists() or current.read_bytes() != data:
        write_bytes(current, data)
    stamp_path = current.parent / "timestamp.txt"
    if not stamp_path.exists() or stamp_path.read_text() != stamp:
        write_bytes(stamp_path, stamp.encode())
    return latest["file"]


def _store(course: Course, assignment: str, student: str, data: bytes, when: datetime,
           time_from: str, origin: str) -> Stored:
    _keep_legacy(course, assignment, student)
    version, new = _add_version(course, assignment, student, data, when, time_from, origin)
    graded = _update_current(course, assignment, student)
    return Stored(student, course.submission_path(assignment, student), version, when,
                  time_from, graded == version.name, new)


def _check(course: Course, assignment: str, student: str, size: int, origin: str) -> None:
    check_student_id(student)
    if course.stored_variant(assignment, student) is None:
        raise CourseError(f"{origin}: {student} is not on the roster of {assignment} "
                          "(release it to them first)")
    if size > MAX_BYTES:
        raise CourseError(f"{origin}: larger than {MAX_BYTES // 1024**2} MB")


# ---------------------------------------------------------------------- the command
def collect(course: Course, assignment: str, file: Path, student: str | None,
            submitted_at: str | None = None, zip_timezone: str = ZIP_TIMEZONE) -> list[Stored]:
    """Store ``file`` (a notebook, or a zip of notebooks); what was stored, per file."""
    registry.get(assignment)
    file = Path(file)
    if not file.is_file():
        raise CourseError(f"{file}: no such file")
    if zipfile.is_zipfile(file):
        if submitted_at:
            raise CourseError(f"{file}: --submitted-at is for a single notebook; a zip's "
                              "members carry their own dates")
        return _collect_zip(course, assignment, file, student, zip_timezone)
    if file.suffix.lower() == ".zip":
        raise CourseError(f"{file}: not a readable zip archive")
    if student is None:
        raise CourseError(f"{file}: give --student for a single notebook")
    if submitted_at:
        when, time_from = parse_time(submitted_at, "--submitted-at"), "--submitted-at"
    else:
        when = datetime.now(UTC).replace(microsecond=0)
        time_from = "no --submitted-at: the time of collection"
    size = file.stat().st_size
    _check(course, assignment, student, size, str(file))
    return [_store(course, assignment, student, file.read_bytes(), when, time_from, str(file))]


def _collect_zip(course: Course, assignment: str, file: Path, student: str | None,
                 zone: str) -> list[Stored]:
    known = {s: {} for s in course.roster(assignment)}
    extra = roster_file.load(course)
    known = {s: extra.get(s, {}) for s in known}
    try:
        with zipfile.ZipFile(file) as zf:
            members = [m for m in zf.infolist() if m.filename.endswith(".ipynb")
                       and not m.is_dir() and "__MACOSX" not in m.filename]
            if not members:
                raise CourseError(f"{file}: the zip holds no .ipynb file")
            checked = []
            for m in members:  # every member is checked before anything is stored
                origin = f"{file}:{m.filename}"
                if student and len(members) == 1:
                    who = student
                else:
                    try:
                        who = student_of(m.filename, known)
                    except CourseError as exc:
                        raise CourseError(f"{file}: {exc}") from None
                _check(course, assignment, who, m.file_size, origin)
                when, time_from = member_time(m, zone)
                if _CANVAS.match(Path(m.filename).parts[0]) and "_LATE_" in m.filename:
                    time_from += "; Canvas marked it LATE"
                data = zf.read(m)
                if len(data) > MAX_BYTES:
                    raise CourseError(f"{origin}: larger than {MAX_BYTES // 1024**2} MB")
                checked.append((who, data, when, time_from, origin))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, NotImplementedError) as exc:
        raise CourseError(f"{file}: a broken zip archive ({exc}); nothing was stored") \
            from None
    return [_store(course, assignment, *item) for item in checked]
