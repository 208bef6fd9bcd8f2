"""The simulated Barrett WAM (installed as vic.plant): wam7.urdf, the robot description that
vic.model.robot shares with the symbolic model, and vic.plant.wam.WamPlant, a PyBullet
simulation of it under torque control."""
