"""Files a user reads: written so that a failure leaves the old file or nothing, and named
readably after the task they come from."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path


def write_text_atomic(path: Path, text: str) -> Path:
    """Write `text` to `path` through a temporary file in the same folder, renamed at the
    end; the file gets an ordinary new file's permissions (mkstemp makes it private)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".relotamp-", suffix=path.suffix[:20], dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        give_ordinary_permissions(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def give_ordinary_permissions(path: str | Path) -> None:
    """Give a temporary file an ordinary new file's permissions (0666 less the umask):
    `tempfile.mkstemp` makes it private (0600), and the renamed file would stay so."""
    umask = os.umask(0o022)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


def readable_stem(source: str | Path) -> str:
    """A short file-name stem for a task source: 'scenario:boss-m10-v1#3' -> 'boss-m10-v1_3',
    '../data/data_4o.txt#2' -> 'data_4o_2', 'tasks/three_blocks.yaml' -> 'three_blocks'."""
    text = str(source)
    text, _, index = text.rpartition("#") if "#" in text else (text, "", "")
    scheme, sep, rest = text.partition(":")
    if sep and re.fullmatch(r"[a-z][a-z0-9_-]+", scheme) and not rest.startswith("//"):
        text = rest
    stem = Path(text.rstrip("/")).name
    for suffix in (".yaml", ".yml", ".json", ".txt", ".jsonl"):
        if stem.lower().endswith(suffix):
            stem = stem[: -len(suffix)]
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", stem).strip("._") or "task"
    return f"{stem}_{index}" if index else stem
