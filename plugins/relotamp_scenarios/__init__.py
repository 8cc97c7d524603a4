"""Built-in task loader for benchmark scenario instances: `scenario:NAME#N`."""
