//! Depth frames and the S1 smart-camera UDP source.
