"""Resumable pieces of a study part: a ``geardyn.storage.ChunkStore`` in the part's work
directory keeps, per finished piece, what it computed and the size and SHA-256 of every file it
wrote, so a killed part restarts at its first unfinished piece and a stored piece whose files
changed, were truncated or deleted is recomputed."""

from __future__ import annotations

from pathlib import Path

from ..storage import ChunkStore, check_record, file_record


def part_pieces(work: Path, part) -> ChunkStore:
    """The resumable store of a part's pieces (settings: the part's kind and settings; a store
    of other settings is started afresh)."""
    return ChunkStore(work / "pieces", {"kind": part.kind, "settings": part.settings},
                      overwrite=True)


def stored_piece(pieces: ChunkStore, work: Path, key: str, compute) -> dict:
    """The record of the piece ``key``: reused when it is done and every file it recorded still
    matches its size and SHA-256; otherwise ``compute()`` -- returning ``(meta, files)``, files
    relative to ``work`` -- runs and the piece is recorded as ``{**meta, "files": {file:
    record}}`` (read back as a resumed run reads it)."""
    if pieces.is_done(key):
        done = pieces.meta(key)
        if all(check_record(work / rel, rec) is None for rel, rec in done["files"].items()):
            return done
    meta, files = compute()
    pieces.mark_done(key, {**meta, "files": {rel: file_record(work / rel) for rel in files}})
    return pieces.meta(key)
