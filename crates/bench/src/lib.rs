//! Benchmarks of atmo live in `benches/`; this library is empty.
