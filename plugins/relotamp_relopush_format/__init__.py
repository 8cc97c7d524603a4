"""Built-in task loader for the ReloPush benchmark text format (one task per line)."""
