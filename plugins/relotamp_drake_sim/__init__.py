"""Built-in physics validation: a Drake MultibodyPlant simulation of a plan (`drake-sim`)."""
