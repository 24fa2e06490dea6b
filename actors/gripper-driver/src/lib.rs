//! Finger steps, limits and load; backends: sim (Dynamixel later).
