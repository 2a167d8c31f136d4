"""Text of the line-based formats (TRC, ASF, AMC): UTF-8 (a BOM allowed), else Latin-1,
which decodes any byte, so a lab's file with accented marker names is never refused for its
encoding."""

from __future__ import annotations


def decode_text(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")
