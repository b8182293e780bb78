//! The fog preset's scattering density of orders 2..K read from the density table against
//! the reference's own quadrature on the spot, on the same previous order's tables, and the
//! order's multiple scattering read from its table against the ray integrated on the spot
//! on the same density table, at heights between and on the altitude texels (550 nm alone,
//! `ReferenceSettings::fast()`, sun 30 deg from the zenith). Tells whether reading either
//! table between its texels loses or gains light order after order. Each figure is a pair:
//! the table read in the logarithm between altitude texels (the fog's read) / linearly. The
//! density on the spot is computed from the previous order's table read at that altitude,
//! itself between rows there: `--example fog_density_between_rows` computes it from light on
//! the spot instead.
//!
//! `cargo run -p atmo-core --release --example fog_density_orders [-- K]` (K = 8: about 5
//! minutes here).
use atmo_core::parameterisation::{ScatteringAxes, ScatteringParams};
use atmo_core::pathtracer::view_cosines as angles;
use atmo_core::reference::solver::{
    GroundIrradiance, OrderTables, PreviousOrder, multiple_scattering_at, next_order, phase_convolved_incident_light,
};
use atmo_core::reference::{Medium, ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};

fn main() {
    let k: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(8);
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let media = Medium::from_model(&model);
    let settings =
        ReferenceSettings { max_orders: 1, epsilon: 0.0, extrapolate_tail: false, ..ReferenceSettings::fast() };
    let sol = solve(&model, &settings, |_, _| {});
    let axes = sol.axes;
    let linear_axes = ScatteringAxes { altitude_interpolation_in_log: false, ..axes };
    let bottom = model.radii.bottom_m;
    let heights = [0.0, 1.0, 2.0, 4.0, 10.0, 20.0, 35.0, 52.0, 80.0, 109.0, 150.0];
    let views = [
        ("1 deg up", 89.0, 90.0),
        ("5 deg up", 85.0, 90.0),
        ("30 deg up away", 60.0, 180.0),
        ("zenith", 0.0, 0.0),
        ("1 deg down", 91.0, 90.0),
        ("5 deg down", 95.0, 90.0),
        ("30 deg down", 120.0, 90.0),
    ];
    let mut previous_multiple = None;
    let mut previous_irradiance = sol.direct_irradiance.clone();
    for order in 2..=k {
        let start = std::time::Instant::now();
        let previous = match &previous_multiple {
            None => PreviousOrder::SingleTables { rayleigh: &sol.single_rayleigh, mie: sol.single_mie.as_ref() },
            Some(t) => PreviousOrder::Multiple(t),
        };
        let ground = GroundIrradiance::Table(&previous_irradiance);
        let OrderTables { incident_light: incident, multiple_scattering: l, indirect_irradiance: e } =
            next_order(&media, axes, &previous, &previous_irradiance, &settings);
        println!("order {order} ({:.0?}): read from the table / on the spot, J then L", start.elapsed());
        for (name, view_zenith, azimuth) in views {
            let (mu, mu_s, nu) = angles(view_zenith, 30.0, azimuth);
            let (mut line_j, mut line_l) = (format!("  J {name:>15}:"), format!("  L {name:>15}:"));
            for h in heights {
                let r = bottom + h;
                let hits_ground = atmo_core::geometry::ray_intersects_ground(&model.radii, r, mu);
                let p = ScatteringParams { r, mu, mu_s, nu, hits_ground };
                let (ir, im) = phase_convolved_incident_light(
                    &media,
                    axes,
                    &p,
                    &previous,
                    &ground,
                    settings.irradiance_size,
                    &settings,
                );
                let mut out = vec![0.0; 2];
                incident.lookup_all(&model.radii, axes, &p, &mut out);
                let k = media[0].at_radius(r);
                let spot = k.rayleigh_scattering * ir[0] + k.mie_scattering * im[0];
                let read = k.rayleigh_scattering * out[0] + k.mie_scattering * out[1];
                incident.lookup_all(&model.radii, linear_axes, &p, &mut out);
                let read_lin = k.rayleigh_scattering * out[0] + k.mie_scattering * out[1];
                line_j +=
                    &format!(" {h}m {:+.2}/{:+.2}%", 100.0 * (read / spot - 1.0), 100.0 * (read_lin / spot - 1.0));
                let spot = multiple_scattering_at(&media, axes, &p, &incident, &settings.multiple_scattering_march)[0];
                let mut read = vec![0.0];
                l.lookup_all(&model.radii, axes, &p, &mut read);
                let mut read_lin = vec![0.0];
                l.lookup_all(&model.radii, linear_axes, &p, &mut read_lin);
                line_l += &format!(
                    " {h}m {:+.2}/{:+.2}%",
                    100.0 * (read[0] / spot - 1.0),
                    100.0 * (read_lin[0] / spot - 1.0)
                );
            }
            println!("{line_j}\n{line_l}");
        }
        previous_multiple = Some(l);
        previous_irradiance = e;
    }
}
