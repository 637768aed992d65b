//! Cross-crate tests of the workspace live beside this file; this library is empty.
