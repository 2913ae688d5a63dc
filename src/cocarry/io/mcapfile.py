"""An MCAP file's records front to back, as far as they go: what a replay of a damaged
recording can still use.

MCAP keeps a recording's messages in chunks (rosbags writes them of about 1 MiB,
uncompressed). A file cut short ends inside one of them; the records of that chunk before
the cut are still whole, and are read (a compressed chunk cut short gives nothing). A
record longer than :data:`MAX_RECORD_BYTES` is damage, not data: it is refused before it
is read (a sparse file can announce a gigabyte of zeros). Each of these ends the reading
with a :class:`DamagedMcap` that says where, in bytes; the records before it have been
yielded.
"""

from __future__ import annotations

import io
import struct
from collections.abc import Iterator
from typing import IO, Any

MAGIC = b"\x89MCAP0\r\n"
MAX_RECORD_BYTES = 256 * 2**20  # a 4000 × 4000 map is 16 MB; a chunk of them, a few
_CHUNK, _FOOTER = 0x06, 0x02
_CHUNK_HEAD = 8 + 8 + 8 + 4  # start and end times, uncompressed size, CRC (then a string)


class DamagedMcap(ValueError):
    """The file ends early or holds what no MCAP writer writes; the message says where."""


def mcap_records(f: IO[bytes]) -> Iterator[Any]:
    """The records (``mcap.records``) of the MCAP file ``f``, those in chunks one by one,
    up to the footer; :class:`DamagedMcap` where it is cut short or damaged."""
    if f.read(len(MAGIC)) != MAGIC:
        raise DamagedMcap("it does not begin as an MCAP file does")
    while True:
        at = f.tell()
        head = f.read(9)
        if len(head) < 9:
            raise DamagedMcap(f"the file ends at byte {at + len(head):,}, without its footer")
        opcode, length = head[0], struct.unpack("<Q", head[1:])[0]
        if length > MAX_RECORD_BYTES:
            raise DamagedMcap(
                f"a record of {length:,} bytes at byte {at:,}: more than a recording holds "
                f"(at most {MAX_RECORD_BYTES:,}); the file is damaged there"
            )
        body = f.read(length)
        cut = len(body) < length
        if opcode == _CHUNK:
            yield from _chunk(body, cut)
        elif opcode == _FOOTER:
            return
        elif not cut:
            yield from _whole(head + body)
        if cut:
            raise DamagedMcap(
                f"the file ends at byte {at + 9 + len(body):,}, inside a record of "
                f"{length:,} bytes that starts at byte {at:,} (a recording cut short)"
            )


def _whole(data: bytes) -> Iterator[Any]:
    """The records of ``data``, whole records without the magic, until it ends."""
    from mcap.exceptions import EndOfFile
    from mcap.stream_reader import StreamReader

    try:
        yield from StreamReader(io.BytesIO(data), skip_magic=True).records
    except EndOfFile:
        return  # the last whole record read


def _chunk(body: bytes, cut: bool) -> Iterator[Any]:
    """The records inside a chunk's ``body``; of one ``cut`` short, those before the cut
    (when it is not compressed)."""
    if len(body) < _CHUNK_HEAD + 4:
        return
    (name_length,) = struct.unpack_from("<I", body, _CHUNK_HEAD)
    start = _CHUNK_HEAD + 4 + name_length + 8  # past the compression's name and the length
    compression = body[_CHUNK_HEAD + 4 : _CHUNK_HEAD + 4 + name_length]
    if not cut:
        from mcap.records import Chunk
        from mcap.stream_reader import ReadDataStream, breakup_chunk

        yield from breakup_chunk(Chunk.read(ReadDataStream(io.BytesIO(body))))
    elif compression == b"":
        yield from _whole(_whole_records(body[start:]))


def _whole_records(data: bytes) -> bytes:
    """``data`` up to the end of its last whole record (a cut chunk's last is not)."""
    end = 0
    while end + 9 <= len(data):
        (length,) = struct.unpack_from("<Q", data, end + 1)
        if end + 9 + length > len(data):
            break
        end += 9 + length
    return data[:end]
