//! Cross-crate tests of atmo live in `tests/`; this library is empty.
