"""The simulation: robot, IK, rings, the one trial step, the MuJoCo loop and the arm-free replay."""
