"""Built-in method presets: named, versioned combinations of components and parameters."""
