"""Built-in prerelocation by sampling along the object's push axes (ReloPush, ReloPush-B)."""
