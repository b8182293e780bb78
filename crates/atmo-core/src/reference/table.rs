//! CPU tables in exactly the layout of the GPU textures, sampled as a GPU sampler with linear
//! filtering and clamp-to-edge addressing would sample them.
//!
//! Texel `(x, y[, z])` holds `channels` values (one per wavelength), stored at
//! `((z · height + y) · width + x) · channels + c`. A texture coordinate `u` reads texel space
//! `s = u · n - 1/2`, interpolating texels `floor(s)` and `floor(s) + 1` (clamped to the edge)
//! with weight `s - floor(s)`.

use crate::geometry::Radii;
use crate::parameterisation::{
    ScatteringAxes, ScatteringParams, ScatteringTableSize, catmull_rom_weights, nu_slice, nu_slice_weights,
    scattering_texture_lookup, scattering_uvwz,
};

/// The taps of one trilinear sample of a [`Table4`]: the four texels of each of the two
/// altitude planes around it (data offsets of channel 0: `mu_s` texels `x0, x1` of the `mu`
/// row `y0`, then of `y1`), and the fractions of the way from the lower texel to the upper
/// along `mu_s`, `mu` and the altitude.
struct SliceTaps {
    planes: [[usize; 4]; 2],
    sun_fraction: f64,
    view_fraction: f64,
    altitude_fraction: f64,
}

impl SliceTaps {
    /// Channel `c`: bilinear in each altitude plane, then [`between_texels`] between the
    /// planes (in the log with `altitude_in_log`).
    fn value(&self, data: &[f64], c: usize, altitude_in_log: bool) -> f64 {
        let (fx, fy) = (self.sun_fraction, self.view_fraction);
        let weights = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
        let plane = |k: usize| self.planes[k].iter().zip(weights).map(|(&i, w)| w * data[i + c]).sum::<f64>();
        between_texels(plane(0), plane(1), self.altitude_fraction, altitude_in_log)
    }

    /// Channel `c` of the `mu_s` column `x` (0: the lower texel, 1: the upper): linear
    /// between the two `mu` rows in each altitude plane, then [`between_texels`] between the
    /// planes.
    fn column(&self, data: &[f64], c: usize, x: usize, altitude_in_log: bool) -> f64 {
        let plane = |k: usize| {
            let (low, high) = (data[self.planes[k][x] + c], data[self.planes[k][x + 2] + c]);
            low + self.view_fraction * (high - low)
        };
        between_texels(plane(0), plane(1), self.altitude_fraction, altitude_in_log)
    }
}

/// How a read of a [`Table4`] interpolates between the two `mu_s` texels around it.
///
/// Twilight light falls by orders of magnitude over one `mu_s` texel near the planet's
/// shadow (the hazy preset's blue at the ground 2e6-fold, the sun 10.7° down): read
/// linearly, a read at a texel's own `mu_s` moved `1e-7` of a texel by an f32 rounding
/// takes `1e-7 · 2e6 = 0.2` of the dim texel's value from its neighbour, and halfway
/// between two such texels the linear read is the brighter one's half, orders of magnitude
/// above anything exponential-like between them; read in the log, `1e-7 · ln(2e6) = 1.5e-6`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SunAxisRead {
    /// `v0 + f (v1 - v0)`, as an adapter's linear filter reads: the render passes (the sky,
    /// the aerial perspective and the reference's twins of them), whose filtered reads need it.
    Linear,
    /// Linear between texels within [`STEEP_SUN_LOG_RATIO`]`[0]` of each other in the log,
    /// geometric beyond `[1]`, blended between ([`between_suns`]): the precompute's reads
    /// of its own tables (the scattering density and indirect irradiance reading the
    /// previous order, the multiple scattering reading the density, the combine and resample
    /// passes).
    SteepInLog,
}

/// `ln` of the ratio of two neighbouring `mu_s` texels from which a
/// [`SunAxisRead::SteepInLog`] read starts to blend towards the geometric one (100-fold),
/// and from which it is geometric (1e4-fold). Below the first the read is the linear one, as
/// the render's: where the light changes smoothly from one sun to the next the two reads'
/// errors are alike, and read geometrically everywhere the fast preset's sky moved against
/// the path tracer (the zenith with the sun 2° down lost 6% of its blue, linearly 4%; with
/// the sun on the horizon 1.5% of its luminance, linearly +0.2%); only where the light falls
/// by orders of magnitude from one texel to the next is the linear read far off, and
/// ill-conditioned.
pub const STEEP_SUN_LOG_RATIO: [f64; 2] = [2.0 * std::f64::consts::LN_10, 4.0 * std::f64::consts::LN_10];

/// `e^{STEEP_SUN_LOG_RATIO[0]}`: the ratio of two neighbouring `mu_s` texels below which a
/// [`SunAxisRead::SteepInLog`] read is the linear one.
pub const STEEP_SUN_RATIO_FROM: f64 = 100.0;

/// The value a fraction `f` of the way from `lower` to `upper`, two neighbouring `mu_s`
/// texels, read as `sun` says: with [`SunAxisRead::SteepInLog`] and both positive,
/// `(1 - w) linear + w geometric`, `geometric = lower (upper / lower)^f`, `w` the
/// smoothstep of `|ln(upper / lower)|` over [`STEEP_SUN_LOG_RATIO`]; otherwise linear.
pub fn between_suns(lower: f64, upper: f64, f: f64, sun: SunAxisRead) -> f64 {
    let linear = lower + f * (upper - lower);
    if sun == SunAxisRead::Linear || !(lower > 0.0 && upper > 0.0) || f <= 0.0 || f >= 1.0 {
        return linear;
    }
    // Within 100-fold (most reads): `w = 0`, told without the logarithm, which took a tenth
    // of the solver's time.
    if upper < STEEP_SUN_RATIO_FROM * lower && lower < STEEP_SUN_RATIO_FROM * upper {
        return linear;
    }
    let log_ratio = (upper / lower).ln();
    let [from, full] = STEEP_SUN_LOG_RATIO;
    let t = ((log_ratio.abs() - from) / (full - from)).clamp(0.0, 1.0);
    let w = t * t * (3.0 - 2.0 * t);
    if w == 0.0 {
        return linear;
    }
    // Both terms positive: `linear + w (geometric - linear)` lost the geometric read's digits
    // to the linear one's where the texels are far apart (w = 1, geometric 1e-6 of linear).
    (1.0 - w) * linear + w * lower * (f * log_ratio).exp()
}

/// The value a fraction `f` of the way from `lower` to `upper` (two neighbouring texels):
/// `lower + f (upper - lower)`, or with `in_log` `lower (upper / lower)^f = lower^(1 - f)
/// upper^f` where both are positive (exact for a value exponential between the two texels),
/// linear otherwise.
pub fn between_texels(lower: f64, upper: f64, f: f64, in_log: bool) -> f64 {
    if in_log && lower > 0.0 && upper > 0.0 && f > 0.0 && f < 1.0 {
        lower * (f * (upper / lower).ln()).exp()
    } else {
        lower + f * (upper - lower)
    }
}

/// Linear-filter taps of one axis: two texel indices and the weight of the second.
fn taps(u: f64, n: u32) -> (usize, usize, f64) {
    let s = u * n as f64 - 0.5;
    let i = s.floor();
    let f = s - i;
    let last = n as i64 - 1;
    let i0 = (i as i64).clamp(0, last) as usize;
    let i1 = (i as i64 + 1).clamp(0, last) as usize;
    (i0, i1, if f.is_finite() { f } else { 0.0 })
}

/// The `mu` rows a read at `u_mu` takes in a table of `h` rows and their weights: the two
/// around it ([`taps`]), or with `cubic` the four around it within the half of the axis the
/// read lies in (the ground rays' rows `0..h/2`, the sky rays' `h/2..h`: the radiance jumps
/// at the horizon between them) with [`catmull_rom_weights`], a row past the half's end the
/// line through the two inside.
fn mu_row_weights(h: u32, u_mu: f64, cubic: bool) -> [(usize, f64); 4] {
    let (y0, y1, f) = taps(u_mu, h);
    let linear = [(y0, 1.0 - f), (y1, f), (y0, 0.0), (y0, 0.0)];
    let half = (h / 2) as usize;
    let (first, last) = if y0 < half { (0, half.saturating_sub(1)) } else { (half, h as usize - 1) };
    if !cubic || y1 != y0 + 1 || y1 > last || last - first < 2 {
        return linear;
    }
    let w = catmull_rom_weights(f, y0 == first, y1 == last);
    [(y0.saturating_sub(1).max(first), w[0]), (y0, w[1]), (y1, w[2]), ((y1 + 1).min(last), w[3])]
}

/// The altitude planes a read at `u_r` takes in a table of `d` planes and their weights: the
/// two around it ([`taps`]), or with `cubic` the four around it with [`catmull_rom_weights`]
/// (a plane past the ground or the top the line through the two inside).
fn altitude_plane_weights(d: u32, u_r: f64, cubic: bool) -> [(usize, f64); 4] {
    let (z0, z1, f) = taps(u_r, d);
    if !cubic || z1 != z0 + 1 || d < 3 {
        return [(z0, 1.0 - f), (z1, f), (z0, 0.0), (z0, 0.0)];
    }
    let last = d as usize - 1;
    let w = catmull_rom_weights(f, z0 == 0, z1 == last);
    [(z0.saturating_sub(1), w[0]), (z0, w[1]), (z1, w[2]), ((z1 + 1).min(last), w[3])]
}

/// The values `v_k` of altitude planes weighted by `w_k` ([`altitude_plane_weights`]): in
/// their logarithm, `exp(Σ w_k ln v_k)`, where `in_log` and every weighted value is positive
/// (with two planes [`between_texels`]' geometric read); `Σ w_k v_k` otherwise.
fn between_planes(values: &[(f64, f64); 4], in_log: bool) -> f64 {
    if in_log {
        // One pass: the weighted logarithms while every weighted value is positive.
        let (mut used, mut log_sum) = (0, 0.0);
        for &(w, v) in values.iter().filter(|(w, _)| *w != 0.0) {
            if v <= 0.0 || v.is_nan() {
                used = 0;
                break;
            }
            used += 1;
            log_sum += w * v.ln();
        }
        if used > 1 {
            return log_sum.exp();
        }
    }
    values.iter().map(|(w, v)| w * v).sum()
}

/// Channels a cubic read between altitude planes sums at once ([`Table4::lookup_all_at_with`]).
const CUBIC_READ_CHANNELS: usize = 8;

/// One altitude plane's part of a cubic read: its texels at the (`nu` slice, `mu` row)
/// pairs `slice_rows` (offset within the plane, weight), in the two `mu_s` columns
/// `columns`, channels `first..`.
struct PlaneRead<'a> {
    data: &'a [f64],
    /// The plane's first texel.
    plane: usize,
    slice_rows: &'a [(usize, f64)],
    channels: usize,
    first: usize,
    columns: [usize; 2],
}

impl PlaneRead<'_> {
    /// The weighted sums of `n` channels (at most [`CUBIC_READ_CHANNELS`]) in each column,
    /// into `lower` and `upper`: with the channel count a constant, so that the sums stay in
    /// registers (the read's hottest loop; summed in the same order either way).
    fn sums(&self, n: usize, lower: &mut [f64], upper: &mut [f64]) {
        match n {
            1 => self.sums_of::<1>(lower, upper),
            2 => self.sums_of::<2>(lower, upper),
            3 => self.sums_of::<3>(lower, upper),
            4 => self.sums_of::<4>(lower, upper),
            5 => self.sums_of::<5>(lower, upper),
            6 => self.sums_of::<6>(lower, upper),
            7 => self.sums_of::<7>(lower, upper),
            _ => self.sums_of::<CUBIC_READ_CHANNELS>(lower, upper),
        }
    }

    fn sums_of<const N: usize>(&self, lower: &mut [f64], upper: &mut [f64]) {
        let (mut a_sums, mut b_sums) = ([0.0f64; N], [0.0f64; N]);
        let [m0, m1] = self.columns.map(|m| m * self.channels);
        for &(texel, weight) in self.slice_rows {
            let at = (self.plane + texel) * self.channels + self.first;
            let (a, b) = (&self.data[at + m0..][..N], &self.data[at + m1..][..N]);
            for c in 0..N {
                a_sums[c] += weight * a[c];
                b_sums[c] += weight * b[c];
            }
        }
        lower[..N].copy_from_slice(&a_sums);
        upper[..N].copy_from_slice(&b_sums);
    }
}

/// The smallest value [`Table2::sample_all_log`] takes the logarithm of (smaller values and
/// zeros count as it): the transmittance march's cutoff (it returns 0 below `1e-12`, where
/// the GPU's f32 march leaves its own small values), so that a texel past it reads the same
/// on both, and the shaders' twin clamps alike.
pub const MIN_LOG_SAMPLE: f64 = 1e-12;

/// A 2D table (transmittance, irradiance).
#[derive(Debug, Clone, PartialEq)]
pub struct Table2 {
    /// Texels along x.
    pub width: u32,
    /// Texels along y.
    pub height: u32,
    /// Values per texel.
    pub channels: usize,
    /// The values, row by row.
    pub data: Vec<f64>,
}

impl Table2 {
    /// A table of zeros.
    pub fn zeros(width: u32, height: u32, channels: usize) -> Self {
        Self { width, height, channels, data: vec![0.0; width as usize * height as usize * channels] }
    }

    /// Index of the first channel of texel `(x, y)`.
    pub fn index(&self, x: u32, y: u32) -> usize {
        (y as usize * self.width as usize + x as usize) * self.channels
    }

    /// Channel `c` of texel `(x, y)`.
    pub fn get(&self, x: u32, y: u32, c: usize) -> f64 {
        self.data[self.index(x, y) + c]
    }

    /// Bilinear sample of channel `c` at texture coordinates `uv`.
    pub fn sample(&self, uv: [f64; 2], c: usize) -> f64 {
        let mut v = [0.0];
        self.bilinear(uv, c, &mut v, |v| v);
        v[0]
    }

    /// Every channel at `uv` into `out` (shared taps).
    pub fn sample_all(&self, uv: [f64; 2], out: &mut [f64]) {
        let n = self.channels;
        self.bilinear(uv, 0, &mut out[..n], |v| v);
    }

    /// [`Table2::sample`] interpolated in the logarithm ([`Table2::sample_all_log`]).
    pub fn sample_log(&self, uv: [f64; 2], c: usize) -> f64 {
        let mut v = [0.0];
        self.bilinear(uv, c, &mut v, log_of_sample);
        v[0].exp()
    }

    /// [`Table2::sample_all`] interpolated in the logarithm: `exp` of the bilinear sample of
    /// `ln max(v, MIN_LOG_SAMPLE)` (a transmittance table read in its optical depth `-ln T`,
    /// linear in a uniform layer, where `T` falls by more than an e-fold between texels).
    pub fn sample_all_log(&self, uv: [f64; 2], out: &mut [f64]) {
        let n = self.channels;
        self.bilinear(uv, 0, &mut out[..n], log_of_sample);
        out[..n].iter_mut().for_each(|o| *o = o.exp());
    }

    /// The bilinear sample at `uv` of `value(v)` for channels `first..first + out.len()`
    /// (shared taps): what every `sample*` reads.
    fn bilinear(&self, uv: [f64; 2], first: usize, out: &mut [f64], value: impl Fn(f64) -> f64) {
        let (x0, x1, fx) = taps(uv[0], self.width);
        let (y0, y1, fy) = taps(uv[1], self.height);
        let base = |x: usize, y: usize| (y * self.width as usize + x) * self.channels + first;
        let (a, b, c, d) = (base(x0, y0), base(x1, y0), base(x0, y1), base(x1, y1));
        for (k, o) in out.iter_mut().enumerate() {
            let (va, vb) = (value(self.data[a + k]), value(self.data[b + k]));
            let (vc, vd) = (value(self.data[c + k]), value(self.data[d + k]));
            let top = va + fx * (vb - va);
            let bottom = vc + fx * (vd - vc);
            *o = top + fy * (bottom - top);
        }
    }

    /// Adds `other` texel by texel.
    pub fn add(&mut self, other: &Table2) {
        for (a, b) in self.data.iter_mut().zip(&other.data) {
            *a += b;
        }
    }

    /// Adds `other` times a weight per channel (`weights[c]` for channel `c`).
    pub fn add_weighted(&mut self, other: &Table2, weights: &[f64]) {
        add_weighted(&mut self.data, &other.data, weights);
    }

    /// Bytes the table takes on the GPU at `bytes_per_value` (2 for f16, 4 for f32), with
    /// channels padded to 4 per texel as an rgba texture.
    pub fn gpu_bytes(&self, bytes_per_value: usize) -> usize {
        self.width as usize * self.height as usize * self.channels.div_ceil(4) * 4 * bytes_per_value
    }
}

/// `ln max(v, MIN_LOG_SAMPLE)`: a value as the log samplers interpolate it.
fn log_of_sample(v: f64) -> f64 {
    v.max(MIN_LOG_SAMPLE).ln()
}

/// A 4D scattering table packed in a 3D texture of [`ScatteringTableSize::extent_3d`].
#[derive(Debug, Clone, PartialEq)]
pub struct Table4 {
    /// The 4D size.
    pub size: ScatteringTableSize,
    /// Values per texel.
    pub channels: usize,
    /// The values, x fastest, then y, then z.
    pub data: Vec<f64>,
}

impl Table4 {
    /// A table of zeros.
    pub fn zeros(size: ScatteringTableSize, channels: usize) -> Self {
        let [w, h, d] = size.extent_3d();
        Self { size, channels, data: vec![0.0; w as usize * h as usize * d as usize * channels] }
    }

    /// Index of the first channel of texel `(x, y, z)`.
    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        let [w, h, _] = self.size.extent_3d();
        ((z as usize * h as usize + y as usize) * w as usize + x as usize) * self.channels
    }

    /// Channel `c` of texel `(x, y, z)`.
    pub fn get(&self, x: u32, y: u32, z: u32, c: usize) -> f64 {
        self.data[self.index(x, y, z) + c]
    }

    /// Trilinear sample of channel `c` of the 3D texture at `uvw`.
    pub fn sample_3d(&self, uvw: [f64; 3], c: usize) -> f64 {
        self.slice_taps(uvw).value(&self.data, c, false)
    }

    /// The table's value at physical parameters `p`: two trilinear samples in neighbouring
    /// `nu` slices, interpolated by hand ([`Table4::lookup_all`]).
    pub fn lookup(&self, radii: &Radii, axes: ScatteringAxes, p: &ScatteringParams, c: usize) -> f64 {
        let uvwz = scattering_uvwz(radii, self.size, axes, p);
        if axes.nu_interpolation_cubic || axes.mu_interpolation_cubic || axes.altitude_interpolation_cubic {
            let mut out = vec![0.0; self.channels];
            self.lookup_all_at_with(axes, uvwz, SunAxisRead::Linear, &mut out);
            return out[c];
        }
        let (a, b, t) = scattering_texture_lookup(self.size, uvwz);
        let log = axes.altitude_interpolation_in_log;
        let va = self.slice_taps(a).value(&self.data, c, log);
        let vb = self.slice_taps(b).value(&self.data, c, log);
        va + t * (vb - va)
    }

    /// Every channel at `p` into `out` (one mapping, shared taps) as the render passes read:
    /// in each of the two `nu` slices around `p` bilinear in the two altitude planes around
    /// it, the planes then linear or, with `axes.altitude_interpolation_in_log`, geometric in
    /// the altitude ([`ScatteringAxes::altitude_interpolation_in_log`]); the slices linear in
    /// `nu`.
    pub fn lookup_all(&self, radii: &Radii, axes: ScatteringAxes, p: &ScatteringParams, out: &mut [f64]) {
        self.lookup_all_with(radii, axes, p, SunAxisRead::Linear, out);
    }

    /// [`Table4::lookup_all`] with the `mu_s` axis read as `sun` says ([`SunAxisRead`]).
    pub fn lookup_all_with(
        &self,
        radii: &Radii,
        axes: ScatteringAxes,
        p: &ScatteringParams,
        sun: SunAxisRead,
        out: &mut [f64],
    ) {
        self.lookup_all_at_with(axes, scattering_uvwz(radii, self.size, axes, p), sun, out);
    }

    /// [`Table4::lookup_all`] at table coordinates `uvwz` (as
    /// [`crate::parameterisation::scattering_uvwz`] forms them).
    pub fn lookup_all_at(&self, axes: ScatteringAxes, uvwz: [f64; 4], out: &mut [f64]) {
        self.lookup_all_at_with(axes, uvwz, SunAxisRead::Linear, out);
    }

    /// [`Table4::lookup_all_at`] with the `mu_s` axis read as `sun` says ([`SunAxisRead`]):
    /// linear, the render's trilinear samples in the two `nu` slices; or
    /// [`SunAxisRead::SteepInLog`], the `mu_s` columns on either side read in `mu`, the
    /// altitude and `nu`, then [`between_suns`] between the two (one blend a read: the GPU's
    /// multiple-scattering pass takes 1.17x the linear read's time, 1.56x with a blend in
    /// each `mu` row and altitude plane).
    pub fn lookup_all_at_with(&self, axes: ScatteringAxes, uvwz: [f64; 4], sun: SunAxisRead, out: &mut [f64]) {
        if axes.nu_interpolation_cubic || axes.mu_interpolation_cubic || axes.altitude_interpolation_cubic {
            self.lookup_all_cubic(axes, uvwz, sun, out);
            return;
        }
        let (a, b, t) = scattering_texture_lookup(self.size, uvwz);
        let log = axes.altitude_interpolation_in_log;
        out[..self.channels].iter_mut().for_each(|o| *o = 0.0);
        match sun {
            SunAxisRead::Linear => {
                for (uvw, slice_weight) in [(a, 1.0 - t), (b, t)] {
                    if slice_weight == 0.0 {
                        continue;
                    }
                    let taps = self.slice_taps(uvw);
                    for (c, o) in out[..self.channels].iter_mut().enumerate() {
                        *o += slice_weight * taps.value(&self.data, c, log);
                    }
                }
            }
            SunAxisRead::SteepInLog => {
                // The two slices take their mu_s texels within the slice, as the shader does:
                // through the 3D texture's x coordinate a rounding can put one slice's texel
                // space position on a whole texel and the other's a hair below it, and their
                // columns a texel apart.
                let (slice, _) = nu_slice(self.size, uvwz[0]);
                let within = [slice, slice + 1].map(|s| self.slice_taps_within(s, uvwz));
                for (c, o) in out[..self.channels].iter_mut().enumerate() {
                    let column = |x: usize| {
                        let va = within[0].column(&self.data, c, x, log);
                        va + t * (within[1].column(&self.data, c, x, log) - va)
                    };
                    *o = between_suns(column(0), column(1), within[0].sun_fraction, sun);
                }
            }
        }
    }

    /// [`Table4::lookup_all_at_with`] with the four `nu` slices around the read
    /// ([`nu_slice_weights`], `axes.nu_interpolation_cubic`) and/or the four `mu` rows around
    /// it within its half of the axis ([`mu_row_weights`], `axes.mu_interpolation_cubic`)
    /// weighted by Catmull-Rom's cubic, and/or the four altitude planes around it
    /// ([`altitude_plane_weights`], `axes.altitude_interpolation_cubic`, in the logarithm
    /// where the tables are read so); the `mu_s` columns (and otherwise the altitude planes)
    /// read as the linear read reads them. The result is kept non-negative (a cubic overshoots below
    /// a steep fall to zero).
    ///
    /// Read cubically between altitude planes, the `nu` slices, `mu` rows and two `mu_s`
    /// columns are combined within each plane first and the planes then once, `exp(Σ_z w_z
    /// ln P_z)`: one logarithm a plane rather than one a plane, slice and column (an eighth of
    /// them; they took most of a fog solve's time; with the columns combined after the planes,
    /// a fog solve took 1.06x the time, its six views the same to 0.001 points). Between two
    /// planes each slice is read between them apart, then the slices combined.
    fn lookup_all_cubic(&self, axes: ScatteringAxes, uvwz: [f64; 4], sun: SunAxisRead, out: &mut [f64]) {
        let [w, h, d] = self.size.extent_3d();
        let mirrored = axes.nu_axis_in_range && axes.nu_axis_uniform_in_azimuth;
        // Each slice's first column and weight (the unused ones weigh 0).
        let slices = nu_slice_weights(self.size, uvwz[0], axes.nu_interpolation_cubic, mirrored)
            .map(|(j, wj)| ((j * self.size.mu_s) as usize, wj));
        let rows = mu_row_weights(h, uvwz[2], axes.mu_interpolation_cubic);
        let (m0, m1, f_sun) = taps(uvwz[1], self.size.mu_s);
        let planes = altitude_plane_weights(d, uvwz[3], axes.altitude_interpolation_cubic);
        let log = axes.altitude_interpolation_in_log;
        let (w, h, channels) = (w as usize, h as usize, self.channels);
        // The two mu_s columns read for one channel, between themselves, kept non-negative.
        let between_columns = |lower: f64, upper: f64| {
            let v = match sun {
                SunAxisRead::Linear => lower + f_sun * (upper - lower),
                SunAxisRead::SteepInLog => between_suns(lower, upper, f_sun, sun),
            };
            v.max(0.0)
        };
        if axes.altitude_interpolation_cubic {
            // Every channel at once, CUBIC_READ_CHANNELS at a time: a texel's channels and its
            // mu_s neighbour's lie side by side, read together. `sums[m][k][c]`: column m
            // (m0, m1) in plane k, channel `first + c`. The (nu slice, mu row) pairs of
            // non-zero weight, slice by slice, with their weight `w_j w_y` and their texel's
            // offset within a plane: the same in every plane.
            let mut slice_rows = [(0usize, 0.0f64); 16];
            let mut slice_row_count = 0;
            for &(x, wj) in slices.iter().filter(|s| s.1 != 0.0) {
                for &(y, wy) in rows.iter().filter(|r| r.1 != 0.0) {
                    slice_rows[slice_row_count] = (y * w + x, wj * wy);
                    slice_row_count += 1;
                }
            }
            for first in (0..channels).step_by(CUBIC_READ_CHANNELS) {
                let n = CUBIC_READ_CHANNELS.min(channels - first);
                let mut sums = [[[0.0f64; CUBIC_READ_CHANNELS]; 4]; 2];
                for (k, &(z, wz)) in planes.iter().enumerate() {
                    if wz == 0.0 {
                        continue;
                    }
                    let read = PlaneRead {
                        data: &self.data,
                        plane: z * h * w,
                        slice_rows: &slice_rows[..slice_row_count],
                        channels,
                        first,
                        columns: [m0, m1],
                    };
                    let [lower, upper] = &mut sums;
                    read.sums(n, &mut lower[k], &mut upper[k]);
                }
                for c in 0..n {
                    // The two columns within each plane first, then the planes: one
                    // logarithm a plane rather than one a plane and column.
                    let plane = |k: usize| (planes[k].1, between_columns(sums[0][k][c], sums[1][k][c]));
                    out[first + c] = between_planes(&std::array::from_fn(plane), log).max(0.0);
                }
            }
            return;
        }
        // Channel `c` of column `x` (a nu slice's first column plus the mu_s texel) in
        // altitude plane `z`: its mu rows weighted.
        let rows_of = |x: usize, z: usize, c: usize| {
            rows.iter().map(|&(y, wy)| wy * self.data[((z * h + y) * w + x) * channels + c]).sum::<f64>()
        };
        let ((z0, _), (z1, f)) = (planes[0], planes[1]);
        for (c, o) in out[..channels].iter_mut().enumerate() {
            // One mu_s column m: each nu slice's rows in the two altitude planes, between them.
            let column = |m: usize| {
                slices
                    .iter()
                    .filter(|s| s.1 != 0.0)
                    .map(|&(x, wj)| wj * between_texels(rows_of(x + m, z0, c), rows_of(x + m, z1, c), f, log))
                    .sum::<f64>()
            };
            *o = between_columns(column(m0), column(m1));
        }
    }

    /// The taps of a trilinear sample of the 3D texture at `uvw`.
    fn slice_taps(&self, uvw: [f64; 3]) -> SliceTaps {
        self.taps_with_x(taps(uvw[0], self.size.extent_3d()[0]), [uvw[1], uvw[2]])
    }

    /// The taps of a sample in `nu` slice `slice` at table coordinates `uvwz`, its `mu_s`
    /// texels within the slice (clamped to its edges, as `sample_table_slice` in WGSL).
    fn slice_taps_within(&self, slice: u32, uvwz: [f64; 4]) -> SliceTaps {
        let (i0, i1, fx) = taps(uvwz[1], self.size.mu_s);
        let first = (slice * self.size.mu_s) as usize;
        self.taps_with_x((first + i0, first + i1, fx), [uvwz[2], uvwz[3]])
    }

    /// The taps at the 3D texture's columns `x` (two texels and the weight of the second)
    /// and `(u_mu, u_r)`.
    fn taps_with_x(&self, x: (usize, usize, f64), mu_r: [f64; 2]) -> SliceTaps {
        let [w, h, d] = self.size.extent_3d();
        let (x0, x1, fx) = x;
        let (y0, y1, fy) = taps(mu_r[0], h);
        let (z0, z1, fz) = taps(mu_r[1], d);
        let base = |x: usize, y: usize, z: usize| ((z * h as usize + y) * w as usize + x) * self.channels;
        let plane = |z: usize| [base(x0, y0, z), base(x1, y0, z), base(x0, y1, z), base(x1, y1, z)];
        SliceTaps { planes: [plane(z0), plane(z1)], sun_fraction: fx, view_fraction: fy, altitude_fraction: fz }
    }

    /// Adds `other` texel by texel.
    pub fn add(&mut self, other: &Table4) {
        for (a, b) in self.data.iter_mut().zip(&other.data) {
            *a += b;
        }
    }

    /// Adds `other` times a weight per channel (`weights[c]` for channel `c`; a table of
    /// `2n` channels takes `n` weights, each for channels `c` and `n + c`).
    pub fn add_weighted(&mut self, other: &Table4, weights: &[f64]) {
        add_weighted(&mut self.data, &other.data, weights);
    }

    /// Bytes the table takes on the GPU at `bytes_per_value`, channels padded to 4.
    pub fn gpu_bytes(&self, bytes_per_value: usize) -> usize {
        let [w, h, d] = self.size.extent_3d();
        w as usize * h as usize * d as usize * self.channels.div_ceil(4) * 4 * bytes_per_value
    }
}

/// `a += w_c b` texel by texel, channel `c` of a texel of `k` channels weighted by
/// `weights[c % weights.len()]`.
fn add_weighted(a: &mut [f64], b: &[f64], weights: &[f64]) {
    let n = weights.len().max(1);
    for (i, (x, y)) in a.iter_mut().zip(b).enumerate() {
        *x += weights.get(i % n).copied().unwrap_or(1.0) * y;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn between_texels_reads_an_exponential_exactly_in_the_log() {
        // v(h) = e^{h/50}, texels at 52 and 109 m (the fog's): halfway the linear read is
        // (1 + R) / (2 sqrt R) - 1 = 15.6% high for R = e^{57/50}, the log read exact.
        let v = |h: f64| (h / 50.0).exp();
        let (lo, hi) = (v(52.0), v(109.0));
        for f in [0.1, 0.5, 0.9] {
            let exact = v(52.0 + f * 57.0);
            assert!((between_texels(lo, hi, f, true) / exact - 1.0).abs() < 1e-12);
        }
        let r = (57.0f64 / 50.0).exp();
        let halfway = between_texels(lo, hi, 0.5, false) / v(80.5) - 1.0;
        assert!((halfway - ((1.0 + r) / (2.0 * r.sqrt()) - 1.0)).abs() < 1e-12 && halfway > 0.15);
        // A zero falls back to linear; the ends are the texels.
        assert_eq!(between_texels(0.0, 2.0, 0.25, true), 0.5);
        assert_eq!(between_texels(3.0, 7.0, 0.0, true), 3.0);
        assert_eq!(between_texels(3.0, 7.0, 1.0, true), 7.0);
    }

    #[test]
    fn taps_follow_gpu_linear_filtering() {
        assert_eq!(taps(0.5 / 4.0, 4), (0, 1, 0.0));
        assert_eq!(taps(0.0, 4), (0, 0, 0.5));
        let (a, b, f) = taps(1.0, 4);
        assert_eq!((a, b), (3, 3));
        assert!((f - 0.5).abs() < 1e-12);
        let (a, b, f) = taps(0.25, 4); // texel space 0.5: halfway between 0 and 1
        assert_eq!((a, b), (0, 1));
        assert!((f - 0.5).abs() < 1e-12);
    }

    #[test]
    fn log_sampling_interpolates_an_exponential_exactly() {
        // T = exp(-2 x - 3 y) on texel centres: read between them in -ln T it is exact, where
        // the bilinear read of T is high (by cosh(1) - 1 of the e-fold between two texels).
        let mut t = Table2::zeros(4, 3, 2);
        for y in 0..3 {
            for x in 0..4 {
                let i = t.index(x, y);
                t.data[i] = (-2.0 * x as f64 - 3.0 * y as f64).exp();
                t.data[i + 1] = if x == 0 { 0.0 } else { 0.5 };
            }
        }
        let uv = [1.5 / 4.0, 1.25 / 3.0];
        let exact = (-2.0f64 * 1.0 - 3.0 * 0.75).exp();
        assert!((t.sample_log(uv, 0) / exact - 1.0).abs() < 1e-12);
        assert!(t.sample(uv, 0) > 1.2 * exact);
        assert_eq!(t.sample_log([2.5 / 4.0, 0.5 / 3.0], 0), t.get(2, 0, 0));
        // Zeros count as MIN_LOG_SAMPLE: halfway between 0 and 0.5 the log read is ~7e-7.
        let halfway = t.sample_log([1.0 / 4.0, 0.5 / 3.0], 1);
        assert!((halfway / (MIN_LOG_SAMPLE * 0.5).sqrt() - 1.0).abs() < 1e-9, "{halfway}");
        let mut all = [0.0; 2];
        t.sample_all_log(uv, &mut all);
        assert_eq!(all, [t.sample_log(uv, 0), t.sample_log(uv, 1)]);
    }

    #[test]
    fn table2_sampling_reproduces_texels_and_interpolates() {
        let mut t = Table2::zeros(4, 2, 2);
        for y in 0..2 {
            for x in 0..4 {
                let i = t.index(x, y);
                t.data[i] = x as f64 + 10.0 * y as f64;
                t.data[i + 1] = -1.0;
            }
        }
        assert_eq!(t.get(2, 1, 0), 12.0);
        assert_eq!(t.sample([2.5 / 4.0, 1.5 / 2.0], 0), 12.0);
        assert!((t.sample([2.0 / 4.0, 1.0 / 2.0], 0) - 6.5).abs() < 1e-12);
        assert_eq!(t.sample([0.3, 0.3], 1), -1.0);
        let mut all = [0.0; 2];
        t.sample_all([0.3, 0.7], &mut all);
        assert_eq!(all, [t.sample([0.3, 0.7], 0), t.sample([0.3, 0.7], 1)]);
        let mut u = t.clone();
        u.add(&t);
        assert_eq!(u.get(2, 1, 0), 24.0);
        assert_eq!(t.gpu_bytes(4), 4 * 2 * 4 * 4);
    }

    /// A table of `channels` channels whose texel `(x, y, z)` holds `value(x, y, z, c)`.
    fn table_of(size: ScatteringTableSize, channels: usize, value: impl Fn(u32, u32, u32, usize) -> f64) -> Table4 {
        let mut t = Table4::zeros(size, channels);
        let [w, h, d] = size.extent_3d();
        for z in 0..d {
            for y in 0..h {
                for x in 0..w {
                    let i = t.index(x, y, z);
                    for c in 0..channels {
                        t.data[i + c] = value(x, y, z, c);
                    }
                }
            }
        }
        t
    }

    #[test]
    fn table4_trilinear_sampling_and_lookup() {
        let size = ScatteringTableSize { r: 4, mu: 8, mu_s: 4, nu: 4 };
        let t = table_of(size, 1, |x, y, z, _| x as f64 + 100.0 * y as f64 + 10_000.0 * z as f64);
        let [w, h, d] = size.extent_3d();
        assert_eq!(t.get(3, 2, 1, 0), 10_203.0);
        let centre = |i: u32, n: u32| (i as f64 + 0.5) / n as f64;
        assert_eq!(t.sample_3d([centre(3, w), centre(2, h), centre(1, d)], 0), 10_203.0);
        // A linear field is reproduced exactly between texel centres.
        let v = t.sample_3d([3.0 / w as f64, 2.0 / h as f64, 1.0 / d as f64], 0);
        assert!((v - (2.5 + 150.0 + 5000.0)).abs() < 1e-9);
        // Lookup interpolates between nu slices.
        let radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
        let p = ScatteringParams { r: 6_370_000.0, mu: 0.3, mu_s: 0.2, nu: 0.1, hits_ground: false };
        let v = t.lookup(&radii, ScatteringAxes::uniform(-0.5), &p, 0);
        assert!(v > 0.0 && v < 40_000.0);
        let mut all = [0.0];
        t.lookup_all(&radii, ScatteringAxes::uniform(-0.5), &p, &mut all);
        assert!((all[0] - v).abs() < 1e-9 * v);
        assert_eq!(t.gpu_bytes(2), 16 * 8 * 4 * 4 * 2);
        let mut u = t.clone();
        u.add(&t);
        assert_eq!(u.get(3, 2, 1, 0), 20_406.0);
    }

    #[test]
    fn a_precompute_read_is_geometric_between_suns_far_apart_and_linear_between_near_ones() {
        // v = exp(-15 x) (1 + y) along the mu_s texels x (3.3e6-fold a texel, the hazy
        // twilight's 2e6), linear in the mu rows y; mu_s texel 1 in the planet's shadow in
        // channel 1.
        let size = ScatteringTableSize { r: 2, mu: 4, mu_s: 4, nu: 2 };
        let t = table_of(size, 2, |x, y, _, c| match c {
            0 => (-15.0 * (x % 4) as f64).exp() * (1.0 + y as f64),
            _ => f64::from(x % 4 != 1),
        });
        let axes = ScatteringAxes::uniform(-0.5);
        // nu slice 0, mu_s texel coordinate x, mu row 1, altitude plane 0.
        let uvwz = |x: f64| [0.0, (x + 0.5) / 4.0, 1.5 / 4.0, 0.5 / 2.0];
        let read = |table: &Table4, x: f64, sun: SunAxisRead| {
            let mut out = [0.0; 2];
            table.lookup_all_at_with(axes, uvwz(x), sun, &mut out);
            out
        };
        let exact = (-15.0 * 2.3f64).exp() * 2.0;
        assert!((read(&t, 2.3, SunAxisRead::SteepInLog)[0] / exact - 1.0).abs() < 1e-12);
        assert!(read(&t, 2.3, SunAxisRead::Linear)[0] > 50.0 * exact); // 0.7 e^4.5 = 63 times
        // One f32 rounding of a texel's own coordinate (1.2e-7 texel): 1.8e-6 of the value
        // read geometrically, 0.4 linearly (the neighbour below is 3.3e6 times brighter).
        let moved = |sun| read(&t, 3.0 - 1.2e-7, sun)[0] / t.get(3, 1, 0, 0) - 1.0;
        assert!(moved(SunAxisRead::SteepInLog).abs() < 2e-6, "{}", moved(SunAxisRead::SteepInLog));
        assert!(moved(SunAxisRead::Linear) > 0.3, "{}", moved(SunAxisRead::Linear));
        // A zero (the planet's shadow) reads linearly: a quarter of the way from 0 to 1.
        assert!((read(&t, 1.25, SunAxisRead::SteepInLog)[1] - 0.25).abs() < 1e-12);
        // Texels within 100-fold of each other (here 90-fold) read as the render reads.
        let mut near = t.clone();
        near.data.iter_mut().step_by(2).for_each(|v| *v = v.powf(0.3));
        assert_eq!(read(&near, 2.3, SunAxisRead::SteepInLog), read(&near, 2.3, SunAxisRead::Linear));
        let mut linear = [0.0; 2];
        near.lookup_all_at(axes, uvwz(2.3), &mut linear);
        assert_eq!(linear, read(&near, 2.3, SunAxisRead::Linear));
        // Between 1e2- and 1e4-fold the read passes smoothly from one to the other.
        let blend = |fold: f64| {
            let (lower, upper) = (1.0, fold);
            let g = between_suns(lower, upper, 0.5, SunAxisRead::SteepInLog);
            (g - fold.sqrt()) / (0.5 * (1.0 + fold) - fold.sqrt())
        };
        assert!(blend(99.0) == 1.0 && blend(1e4 + 1.0).abs() < 1e-12);
        let w: Vec<f64> = [2e2, 1e3, 5e3].iter().map(|&k| blend(k)).collect();
        assert!(w[0] > w[1] && w[1] > w[2] && w[0] < 1.0 && w[2] > 0.0, "{w:?}");
        // The shortcut below 100-fold (no logarithm) is the blend's own start: continuous
        // across it, from either side and either order of the texels.
        assert!((STEEP_SUN_RATIO_FROM.ln() / STEEP_SUN_LOG_RATIO[0] - 1.0).abs() < 1e-15);
        for fold in [STEEP_SUN_RATIO_FROM * (1.0 - 1e-12), STEEP_SUN_RATIO_FROM * (1.0 + 1e-12)] {
            for (lower, upper) in [(1.0, fold), (fold, 1.0)] {
                let (read, linear) =
                    (between_suns(lower, upper, 0.3, SunAxisRead::SteepInLog), lower + 0.3 * (upper - lower));
                assert!((read / linear - 1.0).abs() < 1e-14, "{fold}: {read} against {linear}");
            }
        }
    }

    #[test]
    fn a_cubic_nu_read_is_exact_for_quadratics_inside_and_lines_everywhere() {
        // v = q(j) over the nu slices j (constant along the other axes): the linear read
        // overreads a convex q between slices, the cubic one reads it exactly inside, and
        // a line exactly to the ends.
        let size = ScatteringTableSize { r: 2, mu: 4, mu_s: 4, nu: 6 };
        let quadratic = |j: f64| 1.0 + 0.5 * (j - 1.0) * (j - 1.0);
        let line = |j: f64| 2.0 + 0.25 * j;
        let t = table_of(size, 2, |x, _, _, c| {
            let j = (x / size.mu_s) as f64;
            if c == 0 { quadratic(j) } else { line(j) }
        });
        let linear_axes = ScatteringAxes::uniform(-0.5);
        let cubic_axes = ScatteringAxes { nu_interpolation_cubic: true, ..linear_axes };
        let read = |axes: ScatteringAxes, j: f64| {
            let mut out = [0.0; 2];
            t.lookup_all_at_with(axes, [j / 5.0, 0.4, 0.6, 0.3], SunAxisRead::SteepInLog, &mut out);
            out
        };
        for j in [1.25, 2.5, 3.9] {
            let cubic = read(cubic_axes, j);
            assert!((cubic[0] / quadratic(j) - 1.0).abs() < 1e-12, "{j}: {cubic:?}");
            assert!(read(linear_axes, j)[0] > quadratic(j) * (1.0 + 1e-3), "{j}");
        }
        for j in [0.0, 0.3, 2.0, 4.6, 5.0] {
            let (cubic, linear) = (read(cubic_axes, j), read(linear_axes, j));
            assert!((cubic[1] / line(j) - 1.0).abs() < 1e-12, "{j}: {cubic:?}");
            assert!((linear[1] / line(j) - 1.0).abs() < 1e-12, "{j}: {linear:?}");
        }
        // On the slices themselves the read is the texel; the weights sum to 1.
        assert!((read(cubic_axes, 3.0)[0] - quadratic(3.0)).abs() < 1e-12);
        for u in [0.0, 0.1, 0.37, 0.5, 0.93, 1.0] {
            let sum: f64 = nu_slice_weights(size, u, true, false).iter().map(|&(_, w)| w).sum();
            assert!((sum - 1.0).abs() < 1e-12, "{u}: {sum}");
        }
        // Two slices: the cubic read is the linear one.
        let two = ScatteringTableSize { nu: 2, ..size };
        let (cubic, linear) = (nu_slice_weights(two, 0.3, true, false), nu_slice_weights(two, 0.3, false, false));
        assert_eq!(cubic, linear);
        // A steep fall to zero does not read negative.
        let cliff = table_of(size, 1, |x, _, _, _| if x / size.mu_s < 3 { 1.0 } else { 0.0 });
        let mut out = [0.0];
        for j in [3.2, 3.5, 3.8] {
            cliff.lookup_all_at_with(cubic_axes, [j / 5.0, 0.4, 0.6, 0.3], SunAxisRead::Linear, &mut out);
            assert!(out[0] >= 0.0, "{j}: {out:?}");
        }
    }

    #[test]
    fn a_cubic_mu_read_stays_in_its_half_of_the_axis() {
        // v = q(y) within each half of the mu rows, the halves far apart (the horizon's
        // jump): the cubic read is exact for the quadratic inside a half, never mixes the
        // other half in, and the linear read overreads the convex q.
        let size = ScatteringTableSize { r: 2, mu: 16, mu_s: 4, nu: 2 };
        let q = |y: f64| if y < 8.0 { 1.0 + 0.1 * (y - 2.0).powi(2) } else { 100.0 + 3.0 * (y - 12.0).powi(2) };
        let t = table_of(size, 1, |_, y, _, _| q(y as f64));
        let linear_axes = ScatteringAxes::uniform(-0.5);
        let cubic_axes = ScatteringAxes { mu_interpolation_cubic: true, ..linear_axes };
        let read = |axes: ScatteringAxes, y: f64| {
            let mut out = [0.0];
            t.lookup_all_at_with(axes, [0.0, 0.4, (y + 0.5) / 16.0, 0.3], SunAxisRead::SteepInLog, &mut out);
            out[0]
        };
        for y in [1.5, 3.25, 5.5, 9.5, 12.7] {
            assert!((read(cubic_axes, y) / q(y) - 1.0).abs() < 1e-12, "{y}: {}", read(cubic_axes, y));
            assert!(read(linear_axes, y) > q(y) * (1.0 + 1e-4), "{y}");
        }
        // At either side of the horizon's rows (7 and 8) each half reads its own rows alone.
        for y in [6.5, 6.9, 7.0] {
            assert!(read(cubic_axes, y) < 10.0, "{y}: {}", read(cubic_axes, y));
        }
        for y in [8.0, 8.3] {
            assert!(read(cubic_axes, y) > 100.0, "{y}: {}", read(cubic_axes, y));
        }
        let w = mu_row_weights(16, 7.4 / 16.0, true);
        assert!(w.iter().all(|&(y, _)| y < 8), "{w:?}");
    }

    #[test]
    fn a_cubic_altitude_read_in_the_log_is_exact_for_a_saturating_light() {
        // v = exp(q(z)) with q quadratic in the plane index, concave (light that saturates
        // up a fog's top): the cubic read in the logarithm is exact inside and to the ends
        // for its line, the geometric read of two planes low. Without the log, a cubic in v.
        let size = ScatteringTableSize { r: 8, mu: 4, mu_s: 4, nu: 2 };
        let q = |z: f64| -3.0 + 0.9 * z - 0.06 * z * z;
        let line = |z: f64| 0.5 + 0.25 * z;
        let t = table_of(size, 2, |_, _, z, c| if c == 0 { q(z as f64).exp() } else { line(z as f64).exp() });
        let log_axes = ScatteringAxes { altitude_interpolation_in_log: true, ..ScatteringAxes::uniform(-0.5) };
        let cubic_axes = ScatteringAxes { altitude_interpolation_cubic: true, ..log_axes };
        let read = |axes: ScatteringAxes, z: f64| {
            let mut out = [0.0; 2];
            t.lookup_all_at_with(axes, [0.0, 0.4, 0.3, (z + 0.5) / 8.0], SunAxisRead::SteepInLog, &mut out);
            out
        };
        for z in [1.5, 2.25, 4.5, 5.9] {
            let (cubic, geometric) = (read(cubic_axes, z), read(log_axes, z));
            assert!((cubic[0] / q(z).exp() - 1.0).abs() < 1e-12, "{z}: {cubic:?}");
            assert!(geometric[0] < q(z).exp() * (1.0 - 1e-3), "{z}: {geometric:?}");
        }
        for z in [0.0, 0.4, 6.6, 7.0] {
            assert!((read(cubic_axes, z)[1] / line(z).exp() - 1.0).abs() < 1e-12, "{z}");
        }
        // On a plane the read is the texel; in values (no log) the cubic is Catmull-Rom's.
        assert!((read(cubic_axes, 3.0)[0] / q(3.0).exp() - 1.0).abs() < 1e-12);
        let values = ScatteringAxes { altitude_interpolation_in_log: false, ..cubic_axes };
        let v: Vec<f64> = (2..6).map(|z| q(z as f64).exp()).collect();
        let w = catmull_rom_weights(0.5, false, false);
        let expected: f64 = v.iter().zip(w).map(|(v, w)| v * w).sum();
        assert!((read(values, 3.5)[0] / expected - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_cubic_altitude_read_of_many_channels_reads_each_as_a_table_of_its_own() {
        // Read cubically in nu, mu and the altitude (in the log), the channels are summed
        // CUBIC_READ_CHANNELS at a time: 11 channels (two chunks, the second partial) each
        // read as the one-channel table of its values, and a value separable in the
        // altitude and the other axes (exp of a quadratic times anything) read exactly in it.
        let size = ScatteringTableSize { r: 8, mu: 8, mu_s: 4, nu: 5 };
        let value = |x: u32, y: u32, z: u32, c: usize| {
            let (x, y, z, c) = (x as f64, y as f64, z as f64, c as f64);
            (1.0 + 0.3 * c + 0.1 * x + 0.05 * y * y) * (-2.0 + 0.7 * z - 0.05 * z * z + 0.02 * c * z).exp()
        };
        let channels = 11;
        let all = table_of(size, channels, value);
        let axes = ScatteringAxes {
            altitude_interpolation_in_log: true,
            altitude_interpolation_cubic: true,
            nu_interpolation_cubic: true,
            mu_interpolation_cubic: true,
            ..ScatteringAxes::uniform(-0.5)
        };
        for uvwz in [[0.37, 0.41, 0.3, 0.55], [0.05, 0.9, 0.8, 0.07], [0.93, 0.1, 0.6, 0.99]] {
            for sun in [SunAxisRead::Linear, SunAxisRead::SteepInLog] {
                let mut out = vec![0.0; channels];
                all.lookup_all_at_with(axes, uvwz, sun, &mut out);
                for (c, &read) in out.iter().enumerate() {
                    let one = table_of(size, 1, |x, y, z, _| value(x, y, z, c));
                    let mut alone = [0.0];
                    one.lookup_all_at_with(axes, uvwz, sun, &mut alone);
                    assert!((read / alone[0] - 1.0).abs() < 1e-14, "{uvwz:?} channel {c}: {read} against {alone:?}");
                }
            }
        }
        // Separable, linear across the nu slices (0.4 of the way from the first) and on a mu_s
        // column and a mu row: exact between the altitude planes.
        let separable = table_of(size, 1, |x, y, z, _| {
            (1.0 + 0.1 * x as f64 + y as f64) * (0.4 * z as f64 - 0.03 * (z * z) as f64).exp()
        });
        let mut out = [0.0];
        let z = 3.3;
        separable.lookup_all_at_with(
            axes,
            [0.5 / 5.0, 2.5 / 4.0, 3.5 / 8.0, (z + 0.5) / 8.0],
            SunAxisRead::Linear,
            &mut out,
        );
        let expected = (1.0 + 0.1 * (4.0 * 0.4 + 2.0) + 3.0) * (0.4 * z - 0.03 * z * z).exp();
        assert!((out[0] / expected - 1.0).abs() < 1e-12, "{} against {expected}", out[0]);
    }

    #[test]
    fn weighted_addition_weights_each_channel() {
        let mut a = Table2::zeros(2, 1, 2);
        let mut b = Table2::zeros(2, 1, 2);
        b.data.copy_from_slice(&[1.0, 2.0, 3.0, 4.0]);
        a.add_weighted(&b, &[0.5, 2.0]);
        assert_eq!(a.data, vec![0.5, 4.0, 1.5, 8.0]);
    }
}
