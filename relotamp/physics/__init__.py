"""Drake MultibodyPlant models of a task's world, shared by the physics simulator plugin
(`drake-sim`) and the simulated MuSHR car (`relotamp mushr-sim --physics drake`): the
plant of the room and its blocks (`plant`) and the car driven kinematically (`car`).
pydrake is imported only when a plant is built."""
