"""The simulated arms (installed as vic.plant): the shipped robots' URDFs (wam7.urdf, the
Barrett WAM; panda.urdf, the Franka Panda; vic.model.robots describes both) and
vic.plant.arm.ArmPlant, a PyBullet simulation of any of them under torque control."""
