//! fuzzy-sets
