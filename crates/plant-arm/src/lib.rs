//! plant-arm
