//! The `mu_s` texels a solve computes: all of them, or only those of a band of sun zenith
//! angles ([`super::ReferenceSettings::sun_zenith_band_deg`]).
//!
//! The scattering density at a point needs the previous order's light at that point only,
//! so at the point's own sun `mu_s`; a table's `mu_s` columns are coupled only through the
//! march of each order's light along a ray, whose sun cosine drifts as the ray crosses the
//! planet, `mu_s(d) = (r mu_s + d nu) / r(d)`: by `d / r_bottom` radians at most, 0.9° over
//! 100 km on the Earth. A scene with one sun (a test, a still, `atmo sky`) needs only the
//! columns around it and the few a ray's march reaches; the solve's cost is proportional to
//! the columns computed. The columns outside the band hold a copy of the band's edge
//! column, so that a march leaving the band reads a near value rather than zero.

use crate::geometry::Radii;
use crate::parameterisation::{ScatteringAxes, ScatteringTableSize, mu_s_axis_unit};
use crate::reference::table::Table4;

/// The degrees past the drift of an observer's view rays that `atmo sky` and the CPU sky take
/// in their band of suns ([`observer_sun_band_deg`]): 3, for the march of each order's light
/// along the rays of the points on the view rays. Measured against the solve for every sun:
/// within 2.1e-4 on the reference issue's Earth scenarios (`--example sun_band`); in fog the
/// band of the sun alone (its columns and one more either side) was 0.10% off at the
/// ground's horizon, the sun ± 3° the same to 6 digits (four orders).
pub const OBSERVER_SUN_BAND_MARGIN_DEG: f64 = 3.0;

/// The band of suns, zenith angles in degrees, that a solve for one observer at
/// `altitude_m` (clamped to the ground) with the sun at `sun_zenith_deg` needs: the sun's
/// zenith angle, plus and minus the most the sun's zenith angle drifts along any view ray
/// and `margin_deg` more (for the march of each order's light along the rays of the points
/// on it). The drift is the planet-centred angle from the observer to the farthest point a
/// view ray crosses in the atmosphere, that of the ray grazing the ground:
/// `acos(r_bottom / r) + acos(r_bottom / r_top)` (7.8° on the Earth from the ground, 38°
/// from 1000 km up).
pub fn observer_sun_band_deg(radii: &Radii, altitude_m: f64, sun_zenith_deg: f64, margin_deg: f64) -> [f64; 2] {
    let r = radii.bottom_m + altitude_m.max(0.0);
    let drift = ((radii.bottom_m / r).clamp(-1.0, 1.0).acos() + (radii.bottom_m / radii.top_m).clamp(-1.0, 1.0).acos())
        .to_degrees();
    let half = drift + margin_deg.max(0.0);
    [(sun_zenith_deg - half).max(0.0), (sun_zenith_deg + half).min(180.0)]
}

/// Consecutive `mu_s` texel columns `first..=last` of a scattering table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SunTexels {
    /// The first column computed.
    pub first: u32,
    /// The last column computed.
    pub last: u32,
}

impl SunTexels {
    /// Every column of a table of `size`.
    pub fn all(size: ScatteringTableSize) -> Self {
        Self { first: 0, last: size.mu_s.saturating_sub(1) }
    }

    /// The columns of the suns `band` (zenith angles in degrees, either order; `None` or a
    /// bound that is not finite: every column) on the `mu_s` axis of `axes`: the columns
    /// either side of each sun in the band (what a read there interpolates between) and
    /// `extra_columns` more on each side, for the march of a ray that drifts off its column
    /// ([`super::ReferenceSettings::sun_band_extra_columns`]).
    pub fn of_band(
        radii: &Radii,
        axes: ScatteringAxes,
        size: ScatteringTableSize,
        band: Option<[f64; 2]>,
        extra_columns: u32,
    ) -> Self {
        let all = Self::all(size);
        let Some([a, b]) = band else { return all };
        if !(a.is_finite() && b.is_finite()) || size.mu_s < 2 {
            return all;
        }
        // The axis's position in texels, 0 at the first column's centre.
        let texel = |zenith_deg: f64| {
            let mu_s = zenith_deg.clamp(0.0, 180.0).to_radians().cos();
            mu_s_axis_unit(radii, axes, mu_s).clamp(0.0, 1.0) * (size.mu_s - 1) as f64
        };
        let (s0, s1) = (texel(a), texel(b));
        let (lo, hi) = (s0.min(s1), s0.max(s1));
        let extra = extra_columns as f64;
        let first = (lo.floor() - extra).max(0.0) as u32;
        let last = ((hi.floor() + 1.0 + extra) as u32).min(all.last);
        Self { first, last }
    }

    /// The columns a solve with `settings` computes on a table of `size`: those of
    /// [`SunTexels::of_band`] for the settings' band
    /// ([`super::ReferenceSettings::sun_zenith_band_deg`]) widened to the irradiance table's
    /// `mu_s` texels either side of it ([`SunTexels::irradiance_columns`]). The ground's irradiance at a sun of the band is
    /// interpolated between two of them (32 for `fast()`: 4.3° apart at 30°), each
    /// integrated from the scattering tables at its own sun; a band that ended between them
    /// left the ground's horizon 0.3% bright at four orders in fog.
    pub fn of_settings(
        radii: &Radii,
        axes: ScatteringAxes,
        size: ScatteringTableSize,
        settings: &super::ReferenceSettings,
    ) -> Self {
        let width = settings.irradiance_size.width;
        let widened = settings.sun_zenith_band_deg.map(|_| {
            if width < 2 {
                return [0.0, 180.0];
            }
            // The suns of the irradiance texels the solve computes: texel i's cosine is
            // -1 + 2 i / (W - 1).
            let (first, last) = Self::irradiance_columns(settings);
            let zenith = |i: u32| (-1.0 + 2.0 * i as f64 / (width - 1) as f64).clamp(-1.0, 1.0).acos().to_degrees();
            [zenith(last), zenith(first)]
        });
        Self::of_band(radii, axes, size, widened, settings.sun_band_extra_columns)
    }

    /// The irradiance table's `mu_s` texel columns `(first, last)` a solve with `settings`
    /// computes: with a band of suns those from the one below it to the one above it, which
    /// [`SunTexels::of_settings`] widens the scattering tables' band to (further out the
    /// scattering tables hold copies of their band's edge); every column without one.
    pub fn irradiance_columns(settings: &super::ReferenceSettings) -> (u32, u32) {
        let width = settings.irradiance_size.width.max(1);
        let all = (0, width - 1);
        let Some([a, b]) = settings.sun_zenith_band_deg else { return all };
        if !(a.is_finite() && b.is_finite()) || width < 2 {
            return all;
        }
        // Texel i's cosine is -1 + 2 i / (W - 1).
        let position =
            |zenith_deg: f64| (zenith_deg.clamp(0.0, 180.0).to_radians().cos() + 1.0) / 2.0 * (width - 1) as f64;
        let (p0, p1) = (position(a), position(b));
        let first = p0.min(p1).floor().max(0.0) as u32;
        let last = (p0.max(p1).ceil() as u32).min(width - 1);
        (first, last)
    }

    /// The number of columns computed.
    pub fn count(&self) -> u32 {
        self.last - self.first + 1
    }

    /// Whether column `m` is computed.
    pub fn contains(&self, m: u32) -> bool {
        (self.first..=self.last).contains(&m)
    }

    /// Whether the texel at 3D-texture column `x` of a table of `size` is computed (the
    /// columns run `x = nu_index * mu_s + m`).
    pub fn contains_texel_column(&self, size: ScatteringTableSize, x: u32) -> bool {
        self.contains(x % size.mu_s)
    }

    /// Fills every column outside the band with a copy of the band's nearest edge column.
    pub fn extend_edges(&self, table: &mut Table4) {
        let size = table.size;
        let [w, h, d] = size.extent_3d();
        let n = table.channels;
        let index = |x: u32, y: u32, z: u32| ((z as usize * h as usize + y as usize) * w as usize + x as usize) * n;
        for z in 0..d {
            for y in 0..h {
                for j in 0..size.nu {
                    let column = |m: u32| index(j * size.mu_s + m, y, z);
                    let (first, last) = (column(self.first), column(self.last));
                    for m in (0..self.first).chain(self.last + 1..size.mu_s) {
                        let from = if m < self.first { first } else { last };
                        let to = column(m);
                        table.data.copy_within(from..from + n, to);
                    }
                }
            }
        }
    }

    /// Sums `table` per channel over the columns computed.
    pub fn channel_sums(&self, table: &Table4) -> Vec<f64> {
        let size = table.size;
        let n = table.channels;
        let mut sums = vec![0.0; n];
        for (k, texel) in table.data.chunks(n).enumerate() {
            let x = (k as u32) % size.extent_3d()[0];
            if self.contains_texel_column(size, x) {
                sums.iter_mut().zip(texel).for_each(|(s, v)| *s += v);
            }
        }
        sums
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::{Atmosphere, AtmosphereModel};
    use crate::parameterisation::mu_s_from_axis_unit;

    fn setup() -> (Radii, ScatteringAxes, ScatteringTableSize) {
        let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
        (model.radii, model.scattering_axes(), ScatteringTableSize { r: 4, mu: 8, mu_s: 32, nu: 4 })
    }

    /// The zenith angle of column `m`'s centre, degrees.
    fn column_zenith_deg(radii: &Radii, axes: ScatteringAxes, size: ScatteringTableSize, m: u32) -> f64 {
        mu_s_from_axis_unit(radii, axes, m as f64 / (size.mu_s - 1) as f64).acos().to_degrees()
    }

    #[test]
    fn the_irradiance_columns_of_a_band_are_the_texels_either_side_of_it() {
        use super::super::ReferenceSettings;
        use crate::parameterisation::IrradianceTableSize;
        let size = IrradianceTableSize { width: 32, height: 8 };
        let settings = ReferenceSettings { irradiance_size: size, ..ReferenceSettings::coarse() };
        assert_eq!(SunTexels::irradiance_columns(&settings), (0, 31));
        // Texel i's cosine is -1 + 2 i / 31: cos 30° = 0.866 lies between texels 28 and 29.
        let band = |a: f64, b: f64| ReferenceSettings { sun_zenith_band_deg: Some([a, b]), ..settings };
        let cosine = |i: u32| -1.0 + 2.0 * i as f64 / 31.0;
        assert!(cosine(28) < 30f64.to_radians().cos() && 30f64.to_radians().cos() < cosine(29));
        assert_eq!(SunTexels::irradiance_columns(&band(30.0, 30.0)), (28, 29));
        assert_eq!(SunTexels::irradiance_columns(&band(33.0, 27.0)), SunTexels::irradiance_columns(&band(27.0, 33.0)));
        assert_eq!(SunTexels::irradiance_columns(&band(0.0, 180.0)), (0, 31));
        assert_eq!(SunTexels::irradiance_columns(&band(f64::NAN, 30.0)), (0, 31));
    }

    #[test]
    fn an_observer_band_spans_the_drift_of_its_view_rays() {
        let (radii, _, _) = setup();
        let [a, b] = observer_sun_band_deg(&radii, 0.0, 30.0, 3.0);
        // From the ground the ray grazing it reaches the top 7.8 deg of arc away.
        assert!((30.0 - a - 10.8).abs() < 0.05 && (b - 30.0 - 10.8).abs() < 0.05, "{a} {b}");
        let [a, b] = observer_sun_band_deg(&radii, 1e6, 30.0, 3.0);
        assert!(a == 0.0 && (b - 30.0 - 41.0).abs() < 0.2, "{a} {b}");
        assert_eq!(observer_sun_band_deg(&radii, -5.0, 90.0, 0.0), observer_sun_band_deg(&radii, 0.0, 90.0, 0.0));
    }

    #[test]
    fn no_band_or_a_bound_that_is_not_finite_is_every_column() {
        let (radii, axes, size) = setup();
        let all = SunTexels { first: 0, last: 31 };
        assert_eq!(SunTexels::of_band(&radii, axes, size, None, 1), all);
        assert_eq!(SunTexels::of_band(&radii, axes, size, Some([f64::NAN, 30.0]), 1), all);
        assert_eq!(SunTexels::of_band(&radii, axes, size, Some([0.0, f64::INFINITY]), 1), all);
        assert_eq!(all.count(), 32);
    }

    #[test]
    fn a_band_holds_the_columns_around_its_suns_and_its_extra_columns_each_side() {
        let (radii, axes, size) = setup();
        // A band away from the table's ends (its suns between the columns at 75.8 and 69.4°
        // of 32: 44.7° and 0° are the last two, where a band is clamped).
        let band = SunTexels::of_band(&radii, axes, size, Some([75.0, 70.0]), 1);
        assert!(band.count() < size.mu_s, "{band:?}");
        // Whether a sun lies between two columns of `first..=last`.
        let between = |zenith: f64, first: u32, last: u32| {
            (first..last).any(|m| {
                let (a, b) = (column_zenith_deg(&radii, axes, size, m), column_zenith_deg(&radii, axes, size, m + 1));
                (a.min(b)..=a.max(b)).contains(&zenith)
            })
        };
        // Each sun of the band lies between two computed columns that are not the band's edges.
        for zenith in [70.0, 72.5, 75.0] {
            assert!(between(zenith, band.first + 1, band.last - 1), "{zenith} in {band:?}");
        }
        // Without the extra columns the band is one column narrower each side, and each sun
        // still lies between two of its columns.
        let tight = SunTexels::of_band(&radii, axes, size, Some([75.0, 70.0]), 0);
        assert_eq!((tight.first, tight.last), (band.first + 1, band.last - 1));
        for zenith in [70.0, 72.5, 75.0] {
            assert!(between(zenith, tight.first, tight.last), "{zenith} in {tight:?}");
        }
        // Clamped to the table at either end.
        let overhead = SunTexels::of_band(&radii, axes, size, Some([0.0, 0.0]), 1);
        let low = SunTexels::of_band(&radii, axes, size, Some([180.0, 180.0]), 1);
        assert!(overhead.last == 31 || overhead.first == 0, "{overhead:?}");
        assert!(low.first == 0 || low.last == 31, "{low:?}");
        assert!(overhead.count() <= 4 && low.count() <= 4, "{overhead:?} {low:?}");
    }

    #[test]
    fn the_edges_are_copied_outwards_and_the_sums_count_the_band_alone() {
        let size = ScatteringTableSize { r: 2, mu: 2, mu_s: 5, nu: 2 };
        let mut table = Table4::zeros(size, 2);
        let band = SunTexels { first: 1, last: 2 };
        for (k, v) in table.data.iter_mut().enumerate() {
            let x = (k / 2) as u32 % size.extent_3d()[0];
            if band.contains_texel_column(size, x) {
                *v = 1.0 + k as f64;
            }
        }
        let sums = band.channel_sums(&table);
        band.extend_edges(&mut table);
        assert_eq!(band.channel_sums(&table), sums);
        for z in 0..2 {
            for y in 0..2 {
                for j in 0..2 {
                    for c in 0..2 {
                        let at = |m: u32| table.get(j * 5 + m, y, z, c);
                        assert_eq!(at(0), at(1));
                        assert_eq!(at(3), at(2));
                        assert_eq!(at(4), at(2));
                        assert!(at(1) > 0.0 && at(2) > at(1));
                    }
                }
            }
        }
    }
}
