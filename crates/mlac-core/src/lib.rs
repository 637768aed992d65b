//! mlac-core
