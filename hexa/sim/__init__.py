"""The simulated robot: MuJoCo physics behind the emulated servos, in virtual time."""
