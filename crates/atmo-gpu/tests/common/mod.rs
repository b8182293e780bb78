//! Helpers shared by the GPU test binaries.

/// One f32 step up from `x`: how far the nearest f32 above `x`'s rounding lies from it, the
/// unit of the twin tests' conditioning (what one rounding of an input moves a value by).
pub fn ulp(x: f64) -> f64 {
    let f = x as f32;
    (f.next_up() as f64 - f as f64).abs()
}
