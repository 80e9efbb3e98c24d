"""Vehicle logs in: ROS 2 MCAP, ROS 1 bags, topic CSV exports and the project's own MCAP, as a
DataFrame in the FORMATS.md columns (the same conversion as ``auv log convert``; the map file is
documented in docs/logs.md)."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

from auv import _auv
from auv._frames import frame

PathLike = Union[str, "os.PathLike[str]"]


def _map_text(map: Optional[Union[PathLike, str]]) -> Optional[str]:
    """The map's TOML text: read from a path, or given as text (a string with a newline)."""
    if map is None:
        return None
    if isinstance(map, str) and "\n" in map:
        return map
    path = os.fspath(map)
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError as e:
        raise _auv.DataError(f"cannot read the map {path}: {e.strerror}") from None


def read_log(paths: Union[PathLike, Sequence[PathLike]], map: Optional[Union[PathLike, str]] = None,
             *, rate_hz: Optional[float] = None):
    """The logs of one run as a DataFrame in FORMATS.md columns: ``t`` (s, 0 at the first row)
    then SNAME states (NED/FRD, SI, radians, heading unwrapped) and inputs.

    ``paths``: one file or several (MCAP, ROS 1 ``.bag``, CSV exports, a ROS 2 bag directory);
    ``"TOPIC=file.csv"`` names a CSV's topic (default: its file name). ``map``: the map file's
    path or its TOML text (docs/logs.md); it may be left out for MCAP files that ``auv run``
    wrote. ``rate_hz``: rows at this rate instead of the map's time base.

    The frame's ``attrs`` hold ``t0_ns`` (the absolute stamp of ``t = 0``, ns since the epoch)
    and ``report`` (per topic: messages, stamps used, duplicates, out-of-order stamps, gaps).
    The result is accepted by :func:`auv.identify` and :func:`auv.diagnose` as their data.
    """
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    names, t, values, t0_ns, report = _auv.read_log([os.fspath(p) for p in paths], _map_text(map), rate_hz)
    df = frame(names, values)
    df.insert(0, "t", t)
    df.attrs["t0_ns"] = t0_ns
    df.attrs["report"] = report
    return df


def inspect_log(path: PathLike, fields: bool = False) -> List[Dict[str, Any]]:
    """The topics of a log: ``topic``, ``type``, ``encoding``, ``count``, ``first_ns``,
    ``last_ns`` and, with ``fields``, the numeric fields of its message definition."""
    out = []
    for topic, ty, enc, count, first, last, flds in _auv.inspect_log(os.fspath(path), fields):
        out.append({"topic": topic, "type": ty, "encoding": enc, "count": count, "first_ns": first,
                    "last_ns": last, "fields": dict(flds)})
    return out
