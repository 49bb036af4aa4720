"""The vehicle and its surroundings: kinematics, plant, rotors, actuators, sensors, signals."""
