//! nominal-control
