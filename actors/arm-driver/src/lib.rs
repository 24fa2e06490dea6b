//! Arm motions and the safety envelope; backends: sim (Dynamixel later).
