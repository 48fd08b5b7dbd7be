"""rosbag2 sqlite3 storage (`.db3`, the default before ROS 2 Jazzy) read as the MCAP scan is.

The rosbag2_storage_default_plugins schema: `topics(id, name, type, serialization_format, ...)`,
`messages(id, topic_id, timestamp, data)` with the CDR bytes and the receive time in ns, and
from schema version 4 on (ROS 2 Iron) `message_definitions(topic_type, encoding,
encoded_message_definition, ...)`. Read with Python's own sqlite3, opened read-only, messages
in time order (as `ros2 bag play` plays them). `Db3Scan` offers what `mcap_reader` asks of a
scan: `schemas`, `channels`, `messages()`, `problem()`, `finish()`; a message definition
missing from an older bag only matters to the general decoder, which then says so.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from collections.abc import Iterator

from mcap.records import Channel, Schema

from roll_monitor.io.records import ProblemLines

SQLITE_MAGIC = b"SQLite format 3\x00"


class Db3Error(Exception):
    """The file cannot be read as a rosbag2 sqlite3 bag at all."""


class Db3Scan(ProblemLines):
    def __init__(self, path, problems: list | None):
        super().__init__(problems)
        self.path = Path(path)
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        try:
            self.db = sqlite3.connect(f"file:{self.path.absolute()}?mode=ro", uri=True)
            topics = self.db.execute("SELECT id, name, type, serialization_format FROM topics").fetchall()
            definitions = self._definitions()
        except sqlite3.Error as error:
            raise Db3Error(f"{path}: not a readable rosbag2 sqlite3 bag ({error})") from None
        schema_ids: dict[str, int] = {}
        for topic_id, name, type_name, serialization in topics:
            if type_name not in schema_ids:
                schema_ids[type_name] = len(schema_ids) + 1
                encoding, text = definitions.get(type_name, ("ros2msg", ""))
                self.schemas[schema_ids[type_name]] = Schema(schema_ids[type_name], text.encode(), encoding, type_name)
            self.channels[topic_id] = Channel(topic_id, name, serialization, {}, schema_ids[type_name])

    def _definitions(self) -> dict[str, tuple[str, str]]:
        has_table = self.db.execute(
            "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'message_definitions'"
        ).fetchone()[0]
        if not has_table:
            return {}
        rows = self.db.execute("SELECT topic_type, encoding, encoded_message_definition FROM message_definitions")
        return {type_name: (encoding, text) for type_name, encoding, text in rows}

    def messages(self) -> Iterator[tuple[Channel | None, int, int, bytes]]:
        """(channel or None, topic id, receive time ns, CDR bytes) in time order."""
        try:
            for topic_id, timestamp, data in self.db.execute(
                "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id"
            ):
                yield self.channels.get(topic_id), topic_id, timestamp, data
        except sqlite3.Error as error:
            self.problem(f"sqlite3 storage damaged ({error}): the rest of the file is skipped")

    def counts(self, topics: set) -> int:
        wanted = [topic_id for topic_id, channel in self.channels.items() if channel.topic in topics]
        if not wanted:
            return 0
        marks = ",".join("?" * len(wanted))
        return self.db.execute(f"SELECT count(*) FROM messages WHERE topic_id IN ({marks})", wanted).fetchone()[0]

    def first_stamp_ns(self) -> int | None:
        return self.db.execute("SELECT MIN(timestamp) FROM messages").fetchone()[0]


def is_db3(path) -> bool:
    try:
        with open(path, "rb") as file:
            return file.read(len(SQLITE_MAGIC)) == SQLITE_MAGIC
    except OSError:
        return False
