"""Built-in obstacle clearing: straight-line pushes along a contact normal."""
